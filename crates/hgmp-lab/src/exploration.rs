//! How a team explores, in the figures that decide how many tasks it gathers (EXPERIMENTS.md,
//! "Reference mode: how the hunters explore"): the hunters' mean pairwise distance, the tasks
//! gathered and agreed, and the tiles a gathered task costs its gatherers. Computed from the
//! hunters' tiles at every tick and the report, so a mission run here and a recording of one
//! (its frames hold the tiles) give the same figures.

use hgmp_model::grid::{Grid, Tile};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;

use crate::error::LabError;

/// The hunters' mean pairwise Euclidean distance, summed over the ticks seen.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spread {
    sum: f64,
    ticks: u64,
}

impl Spread {
    /// One tick: the hunters stand on `hunters` (a tick with fewer than two counts nothing).
    pub fn add(&mut self, grid: &Grid, hunters: &[Tile]) {
        let mut pairs = 0u64;
        let mut total = 0.0;
        for (i, &a) in hunters.iter().enumerate() {
            for &b in &hunters[i + 1..] {
                total += grid.euclid(a, b);
                pairs += 1;
            }
        }
        if pairs > 0 {
            self.sum += total / pairs as f64;
            self.ticks += 1;
        }
    }

    /// The mean over the ticks (0 without any).
    pub fn mean(&self) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            self.sum / self.ticks as f64
        }
    }
}

/// One mission in-process: its report and its hunters' spread over every tick.
pub fn run(params: &Params) -> Result<(Report, Spread), LabError> {
    let mut spread = Spread::default();
    let mut tiles = Vec::new();
    let hunters = params.agents();
    let report = hgmp_engine::mission::run_inproc_observed(params, |w| {
        tiles.clear();
        tiles.extend(
            hunters
                .iter()
                .filter(|id| id.role == hgmp_model::messages::Role::Hunter)
                .filter_map(|&id| w.position(id)),
        );
        spread.add(w.grid(), &tiles);
    })
    .map_err(|source| LabError::Mission {
        what: format!("mission of seed {}", params.seed),
        source,
    })?;
    Ok((report, spread))
}

/// The figures of a set of missions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Figures {
    pub missions: u32,
    pub gathered: u64,
    pub agreements: u64,
    /// Sum over the missions of their hunters' mean pairwise distance.
    pub pairwise: f64,
    /// Tiles the gatherers moved, all missions together.
    pub gatherer_distance: f64,
    /// Sum of the authors' scores.
    pub authors_score: f64,
}

impl Figures {
    pub fn add(&mut self, report: &Report, spread: &Spread) {
        let m = &report.mission;
        self.missions += 1;
        self.gathered += u64::from(m.gathered);
        self.agreements += u64::from(m.agreements);
        self.pairwise += spread.mean();
        self.gatherer_distance += m.distance_gatherers;
        self.authors_score += m.authors_score;
    }

    fn per_mission(&self, x: f64) -> f64 {
        x / f64::from(self.missions.max(1))
    }

    /// Tasks gathered per mission.
    pub fn gathered_mean(&self) -> f64 {
        self.per_mission(self.gathered as f64)
    }

    pub fn agreements_mean(&self) -> f64 {
        self.per_mission(self.agreements as f64)
    }

    pub fn pairwise_mean(&self) -> f64 {
        self.per_mission(self.pairwise)
    }

    pub fn authors_score_mean(&self) -> f64 {
        self.per_mission(self.authors_score)
    }

    /// Tiles the gatherers moved per task gathered (all missions together).
    pub fn tiles_per_task(&self) -> f64 {
        if self.gathered == 0 {
            0.0
        } else {
            self.gatherer_distance / self.gathered as f64
        }
    }

    /// A row of EXPERIMENTS.md's table: reading, missions, tasks gathered, agreements, mean
    /// pairwise distance, tiles per gathered task, authors' score.
    pub fn row(&self, reading: &str) -> String {
        format!(
            "| {reading} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} |",
            self.missions,
            self.gathered_mean(),
            self.agreements_mean(),
            self.pairwise_mean(),
            self.tiles_per_task(),
            self.authors_score_mean()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hgmp_model::grid::Connectivity;

    #[test]
    fn the_spread_is_the_mean_over_pairs_then_ticks() {
        let g = Grid::open(10, 10, Connectivity::Four);
        let mut s = Spread::default();
        // Three hunters on a line at 0, 3 and 4: pairs 3, 4, 1, mean 8/3.
        s.add(&g, &[g.tile(0, 0), g.tile(3, 0), g.tile(4, 0)]);
        // Two at a 3-4-5 triangle's ends.
        s.add(&g, &[g.tile(0, 0), g.tile(3, 4)]);
        s.add(&g, &[g.tile(0, 0)]);
        assert!((s.mean() - (8.0 / 3.0 + 5.0) / 2.0).abs() < 1e-12);
        assert_eq!(Spread::default().mean(), 0.0);
    }

    #[test]
    fn figures_of_a_mission_run_here() {
        let mut p = Params::paper();
        p.iterations = 200;
        let (report, spread) = run(&p).unwrap();
        assert!(spread.mean() > 0.0);
        let mut f = Figures::default();
        f.add(&report, &spread);
        f.add(&report, &spread);
        assert_eq!(f.missions, 2);
        assert_eq!(f.gathered_mean(), f64::from(report.mission.gathered));
        assert!((f.pairwise_mean() - spread.mean()).abs() < 1e-12);
        assert!(f.row("x").starts_with("| x | 2 | "));
    }
}
