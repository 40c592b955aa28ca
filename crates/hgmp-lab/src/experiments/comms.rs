//! E6 (beyond the paper, SPEC section 12): eta_t when the negotiation's messages take time, get
//! lost or cannot reach a far agent. The cells vary latency (both directions equal), loss and
//! range; the statistics are each cell's means and the latency and the loss at which eta_t (and
//! the tasks gathered) fall to half of the perfect network's, interpolated between grid points,
//! with a paired bootstrap over the missions (seeds) for their confidence intervals.

use serde::{Deserialize, Serialize};

use crate::bootstrap::Bootstrap;
use crate::error::LabError;
use crate::experiments::{Cell, cells_of, single_type};
use crate::stats::{self, Computed, Describe, Interval};
use crate::table::Table;

/// Latencies (ticks, both directions) of the grid.
pub const LATENCIES: [u32; 5] = [0, 1, 2, 4, 8];
/// Loss probabilities of the grid.
pub const LOSSES: [f64; 5] = [0.0, 0.05, 0.1, 0.2, 0.4];
/// Ranges (tiles) of the grid; `None`: unlimited.
pub const RANGES: [Option<f64>; 4] = [None, Some(40.0), Some(20.0), Some(10.0)];

const LATENCY_H: &str = "comms.latency_to_hunter";
const LATENCY_G: &str = "comms.latency_to_gatherer";
const LOSS: &str = "comms.loss";
const RANGE: &str = "comms.range";
/// The keys E6 sets, which `--set` may not.
pub const KEYS: [&str; 4] = [LATENCY_H, LATENCY_G, LOSS, RANGE];

/// Which cells of latency x loss x range E6 runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Grid {
    /// Latency x loss at unlimited range (25 cells), and the ranges at latency 0 and loss 0 (3
    /// more): every figure and statistic, 28 cells.
    #[default]
    Cross,
    /// The full factorial latency x loss x range (100 cells).
    Full,
}

fn cell(latency: u32, loss: f64, range: Option<f64>) -> Cell {
    let mut settings = vec![
        (LATENCY_H.to_owned(), latency.to_string()),
        (LATENCY_G.to_owned(), latency.to_string()),
        (LOSS.to_owned(), format!("{loss:?}")),
    ];
    // Unlimited is the key left out (the config has no word for it).
    if let Some(r) = range {
        settings.push((RANGE.to_owned(), format!("{r:?}")));
    }
    Cell {
        settings,
        ..Cell::default()
    }
}

/// The cells of `grid`, unlimited range first, latency major within a range.
pub fn cells(grid: Grid) -> Vec<Cell> {
    let mut out = Vec::new();
    for range in RANGES {
        for latency in LATENCIES {
            for loss in LOSSES {
                let on_axes = range.is_none() || (latency == 0 && loss == 0.0);
                if grid == Grid::Full || on_axes {
                    out.push(cell(latency, loss, range));
                }
            }
        }
    }
    out
}

/// One cell's means.
#[derive(Debug, Serialize)]
pub struct CellStats {
    pub latency: u32,
    pub loss: f64,
    /// `null`: unlimited.
    pub range: Option<f64>,
    pub missions: usize,
    pub eta_t: Describe,
    /// The 95% Student-t interval of the mean eta_t.
    pub eta_t_ci: Computed<Interval>,
    pub gathered: f64,
    pub gathered_ci: Computed<Interval>,
    pub agreements: f64,
    /// Conversations ended by a timeout (0 where the report has no `comms` section).
    pub timeouts: f64,
    pub voided: f64,
    pub messages_lost: f64,
    pub messages_out_of_range: f64,
}

/// Where a metric's mean falls to half of the perfect network's along one axis.
#[derive(Debug, Serialize)]
pub struct Half {
    /// `eta_t` or `gathered`.
    pub metric: &'static str,
    /// `latency` (at loss 0) or `loss` (at latency 0), both at unlimited range.
    pub axis: &'static str,
    /// The axis' grid values and the metric's mean at each.
    pub grid: Vec<f64>,
    pub mean: Vec<f64>,
    /// The mean with the perfect network, and half of it.
    pub perfect: f64,
    pub half: f64,
    /// The first value where the curve meets half (linear between grid values); `null`: not
    /// on the grid (see `note`).
    pub at: Option<f64>,
    pub note: String,
    /// The bootstrap's percentile interval of `at`; a `null` upper bound: beyond the grid.
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
    /// Resamples in which the mean stayed above half over the whole grid.
    pub resamples_beyond_grid: usize,
    pub bootstrap: Bootstrap,
}

/// E6's statistics.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub cells: Vec<CellStats>,
    /// Where eta_t halves along latency and along loss.
    pub half_latency: Computed<Half>,
    pub half_loss: Computed<Half>,
    /// Where the tasks gathered halve.
    pub gathered_half_latency: Computed<Half>,
    pub gathered_half_loss: Computed<Half>,
}

/// A cell's missions, as the statistics need them.
struct Missions {
    latency: u32,
    loss: f64,
    range: Option<f64>,
    seeds: Vec<u64>,
    eta: Vec<f64>,
    gathered: Vec<f64>,
}

fn mean(v: &[f64]) -> f64 {
    stats::describe(v).mean
}

/// E6's statistics from its per-mission table.
pub fn summarize(table: &Table) -> Result<Stats, LabError> {
    let (seed, range) = (table.column("seed")?, table.column(RANGE).ok());
    let mut all = Vec::new();
    let mut cells = Vec::new();
    for (_, rows) in cells_of(table)? {
        let first = rows[0];
        let range = match range {
            Some(c) if !table.rows[first][c].is_empty() => Some(table.f64_at(first, c)?),
            _ => None,
        };
        let m = Missions {
            latency: table.u64_at(first, table.column(LATENCY_H)?)? as u32,
            loss: table.f64_at(first, table.column(LOSS)?)?,
            range,
            seeds: rows
                .iter()
                .map(|&r| table.u64_at(r, seed))
                .collect::<Result<_, _>>()?,
            eta: table.f64s("eta_t", &rows)?,
            gathered: table.f64s("gathered", &rows)?,
        };
        let col = |name: &str| -> Result<f64, LabError> { Ok(mean(&table.f64s(name, &rows)?)) };
        cells.push(CellStats {
            latency: m.latency,
            loss: m.loss,
            range: m.range,
            missions: rows.len(),
            eta_t: stats::describe(&m.eta),
            eta_t_ci: stats::mean_ci(&m.eta, 0.95).into(),
            gathered: mean(&m.gathered),
            gathered_ci: stats::mean_ci(&m.gathered, 0.95).into(),
            agreements: col("agreements")?,
            timeouts: col("comms_timeouts")?,
            voided: col("comms_voided")?,
            messages_lost: col("messages_lost")?,
            messages_out_of_range: col("messages_out_of_range")?,
        });
        all.push(m);
    }
    let curve = |latency: bool| -> Vec<&Missions> {
        let mut c: Vec<&Missions> = all
            .iter()
            .filter(|m| {
                m.range.is_none()
                    && if latency {
                        m.loss == 0.0
                    } else {
                        m.latency == 0
                    }
            })
            .collect();
        if latency {
            c.sort_by_key(|m| m.latency);
        } else {
            c.sort_by(|a, b| a.loss.total_cmp(&b.loss));
        }
        c
    };
    let boot = Bootstrap::DEFAULT;
    let lat = curve(true);
    let loss = curve(false);
    let xs = |c: &[&Missions], latency: bool| -> Vec<f64> {
        c.iter()
            .map(|m| if latency { m.latency as f64 } else { m.loss })
            .collect()
    };
    let (lx, sx) = (xs(&lat, true), xs(&loss, false));
    Ok(Stats {
        cells,
        half_latency: half("eta_t", "latency", &lx, &of(&lat, false), boot),
        half_loss: half("eta_t", "loss", &sx, &of(&loss, false), boot),
        gathered_half_latency: half("gathered", "latency", &lx, &of(&lat, true), boot),
        gathered_half_loss: half("gathered", "loss", &sx, &of(&loss, true), boot),
    })
}

/// Each cell's (seeds, eta_t or gathered) along a curve.
fn of<'a>(c: &[&'a Missions], gathered: bool) -> Vec<(&'a [u64], &'a [f64])> {
    c.iter()
        .map(|m| {
            let v = if gathered { &m.gathered } else { &m.eta };
            (&m.seeds[..], &v[..])
        })
        .collect()
}

/// The first x where the curve of means falls to half of its first point; `None` and why not.
fn fall_to_half(xs: &[f64], means: &[f64]) -> (Option<f64>, f64, &'static str) {
    let level = means[0] / 2.0;
    let (at, note) = single_type::crossing(xs, means, level);
    let note = match (at, note) {
        (Some(_), _) => "falls to half",
        (None, "above at every ratio") => "stays above half over the whole grid",
        _ => "undefined (not a number somewhere on the curve)",
    };
    (at, level, note)
}

/// Where the curve (x, each cell's seeds and eta_t; the first cell the perfect network) falls
/// to half of its first mean, and the bootstrap interval of that point: the same resampled
/// seeds for every cell, since every cell ran the same seeds (paired).
pub fn half(
    metric: &'static str,
    axis: &'static str,
    xs: &[f64],
    cells: &[(&[u64], &[f64])],
    boot: Bootstrap,
) -> Computed<Half> {
    if cells.len() < 2 || xs.first() != Some(&0.0) {
        return Computed::unavailable(format!(
            "needs the perfect network's cell and at least one more {axis} at unlimited range"
        ));
    }
    if cells.iter().any(|c| c.0 != cells[0].0) {
        return Computed::unavailable(format!(
            "the cells along {axis} ran different seeds, so they cannot be resampled in pairs"
        ));
    }
    let means: Vec<f64> = cells.iter().map(|c| mean(c.1)).collect();
    if !(means[0].is_finite() && means[0] > 0.0) {
        return Computed::unavailable(format!(
            "the perfect network's mean {metric} is {}, so half of it says nothing",
            means[0]
        ));
    }
    let (at, level, note) = fall_to_half(xs, &means);
    let mut values = Vec::with_capacity(boot.resamples);
    for draw in boot.draws(cells[0].1.len()) {
        let m: Vec<f64> = cells
            .iter()
            .map(|c| mean(&draw.iter().map(|&i| c.1[i]).collect::<Vec<_>>()))
            .collect();
        values.push(if m[0].is_finite() && m[0] > 0.0 {
            fall_to_half(xs, &m).0.unwrap_or(f64::INFINITY)
        } else {
            f64::NAN
        });
    }
    let (ci_low, ci_high) = boot.interval(&values);
    Computed::Value(Half {
        metric,
        axis,
        grid: xs.to_vec(),
        mean: means.clone(),
        perfect: means[0],
        half: level,
        at,
        note: note.to_owned(),
        ci_low,
        ci_high,
        resamples_beyond_grid: values.iter().filter(|v| v.is_infinite()).count(),
        bootstrap: boot,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cross_covers_the_figures_and_the_full_grid_every_cell() {
        let cross = cells(Grid::Cross);
        assert_eq!(cross.len(), 25 + 3);
        let full = cells(Grid::Full);
        assert_eq!(full.len(), 5 * 5 * 4);
        assert!(cross.iter().all(|c| full.contains(c)));
        // Unlimited range is the key left out; latency is the same both ways.
        assert_eq!(
            cross[0].overrides().collect::<Vec<_>>(),
            [
                "comms.latency_to_hunter=0",
                "comms.latency_to_gatherer=0",
                "comms.loss=0.0"
            ]
        );
        assert_eq!(
            cross[25].overrides().last().as_deref(),
            Some("comms.range=40.0")
        );
        let ranged: Vec<_> = cross[25..]
            .iter()
            .map(|c| c.settings[2].1.clone())
            .collect();
        assert_eq!(ranged, ["0.0"; 3], "the range sweep is at loss 0");
    }

    fn linear(slope: f64, n: usize) -> Vec<Vec<f64>> {
        // eta_t = 1 - slope x at x = 0, 1, 2, 4, 8, with +-0.05 noise by seed.
        [0.0, 1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|x| {
                (0..n)
                    .map(|s| 1.0 - slope * x + if s % 2 == 0 { 0.05 } else { -0.05 })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn half_is_interpolated_between_grid_points() {
        let xs = [0.0, 1.0, 2.0, 4.0, 8.0];
        let seeds: Vec<u64> = (0..20).collect();
        // Means 1, 0.9, 0.8, 0.6, 0.2: half (0.5) between 4 and 8, at 4 + 0.1 / 0.4 * 4 = 5.
        let eta = linear(0.1, 20);
        let cells: Vec<(&[u64], &[f64])> = eta.iter().map(|e| (&seeds[..], &e[..])).collect();
        let h = half("eta_t", "latency", &xs, &cells, Bootstrap::DEFAULT);
        let h = h.value().expect("computed");
        assert!((h.at.unwrap() - 5.0).abs() < 1e-12, "{h:?}");
        assert!((h.half - 0.5).abs() < 1e-12);
        let (lo, hi) = (h.ci_low.unwrap(), h.ci_high.unwrap());
        assert!(lo < 5.0 && 5.0 < hi && hi - lo < 1.0, "{lo} {hi}");
        assert_eq!(h.resamples_beyond_grid, 0);
        // Never below half: no point, an open upper bound.
        let flat = linear(0.01, 20);
        let cells: Vec<(&[u64], &[f64])> = flat.iter().map(|e| (&seeds[..], &e[..])).collect();
        let h = half("eta_t", "loss", &xs, &cells, Bootstrap::DEFAULT);
        let h = h.value().unwrap();
        assert_eq!(h.at, None);
        assert_eq!(h.ci_high, None);
        assert_eq!(h.resamples_beyond_grid, 1000);
        assert_eq!(h.note, "stays above half over the whole grid");
    }

    #[test]
    fn a_wide_spread_gives_a_wide_interval() {
        let xs = [0.0, 1.0, 2.0, 4.0, 8.0];
        let seeds: Vec<u64> = (0..20).collect();
        let noisy: Vec<Vec<f64>> = linear(0.1, 20)
            .into_iter()
            .enumerate()
            .map(|(k, v)| {
                v.iter()
                    .enumerate()
                    .map(|(s, e)| e + if k > 0 { (s as f64 - 9.5) * 0.04 } else { 0.0 })
                    .collect()
            })
            .collect();
        let cells: Vec<(&[u64], &[f64])> = noisy.iter().map(|e| (&seeds[..], &e[..])).collect();
        let h = half("eta_t", "latency", &xs, &cells, Bootstrap::DEFAULT);
        let h = h.value().unwrap();
        let tight = linear(0.1, 20);
        let cells: Vec<(&[u64], &[f64])> = tight.iter().map(|e| (&seeds[..], &e[..])).collect();
        let t = half("eta_t", "latency", &xs, &cells, Bootstrap::DEFAULT);
        let t = t.value().unwrap();
        let width = |h: &Half| h.ci_high.unwrap() - h.ci_low.unwrap();
        assert!(width(h) > 2.0 * width(t), "{} vs {}", width(h), width(t));
    }

    #[test]
    fn unusable_curves_say_why() {
        let seeds: Vec<u64> = (0..3).collect();
        let other: Vec<u64> = (3..6).collect();
        let eta = [1.0, 1.0, 1.0];
        let zero = [0.0, 0.0, 0.0];
        let b = Bootstrap::DEFAULT;
        assert!(
            half("eta_t", "latency", &[0.0], &[(&seeds, &eta)], b)
                .value()
                .is_none()
        );
        let c = [(&seeds[..], &eta[..]), (&other[..], &eta[..])];
        assert!(
            half("eta_t", "latency", &[0.0, 1.0], &c, b)
                .value()
                .is_none()
        );
        let c = [(&seeds[..], &zero[..]), (&seeds[..], &eta[..])];
        assert!(
            half("eta_t", "latency", &[0.0, 1.0], &c, b)
                .value()
                .is_none()
        );
        let c = [(&seeds[..], &eta[..]), (&seeds[..], &eta[..])];
        assert!(
            half("eta_t", "latency", &[1.0, 2.0], &c, b)
                .value()
                .is_none()
        );
    }

    #[test]
    fn the_mean_interval_covers_the_mean() {
        let i = stats::mean_ci(&[1.0, 2.0, 3.0, 4.0], 0.95).unwrap();
        // t(0.975, 3) = 3.182; sd = 1.291; half-width 2.054.
        assert!(
            (i.low - 0.446).abs() < 1e-3 && (i.high - 4.554).abs() < 1e-3,
            "{i:?}"
        );
        assert!(stats::mean_ci(&[1.0], 0.95).is_err());
    }
}
