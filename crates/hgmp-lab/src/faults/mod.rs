//! `hgmp experiment faults` (E7, beyond the paper): what losing agents does to the scheme.
//! Hunters or gatherers are killed at random ticks at a per-tick rate; lost agents are never
//! restarted, restarted at once, or restarted after a backoff; a lost gatherer's tasks wait a
//! short or a long recovery window. Each cell's eta_t and tasks gathered get means with 95%
//! Student-t intervals, beside the faults played and what became of the tasks (none lost).

mod figure;
pub mod sweep;

use hgmp_model::fault_plan::RejoinRule;
use hgmp_model::faults::{Cut, FaultKind, FaultSpec, Target, When};
use hgmp_model::messages::Role;
use serde::Serialize;

use crate::error::LabError;
use crate::output::Files;
use crate::runner::Progress;
use crate::seeds::SeedRange;
use crate::stats::{self, Computed, Interval};
use crate::table::{Table, num};
pub use sweep::{FaultCell, Run, Sweep};

/// The name of the experiment, the stem of its files.
pub const NAME: &str = "faults";
/// Kill rates (per tick, of a random agent of the role) of the grid.
pub const RATES: [f64; 3] = [0.002, 0.005, 0.01];
/// Recovery windows (ticks) of the grid.
pub const WINDOWS: [u32; 2] = [5, 50];
/// Ticks before the first restart of the `backoff` policy (doubled after each).
pub const BACKOFF: u32 = 16;
const WINDOW_KEY: &str = "mission.recovery_window";

/// How lost agents come back.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    Never,
    /// Restarted in the tick after the loss.
    Immediate,
    /// Restarted `BACKOFF` ticks after the loss, doubled after each restart.
    Backoff,
}

impl Policy {
    pub const ALL: [Policy; 3] = [Policy::Never, Policy::Immediate, Policy::Backoff];

    pub fn name(self) -> &'static str {
        match self {
            Policy::Never => "never",
            Policy::Immediate => "immediate",
            Policy::Backoff => "backoff",
        }
    }

    fn rule(self) -> RejoinRule {
        RejoinRule {
            restart: self != Policy::Never,
            max: u32::MAX,
            backoff_ticks: if self == Policy::Backoff { BACKOFF } else { 0 },
        }
    }
}

/// What one cell of E7 is; the first cell (no faults) has no role.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Setting {
    pub role: Option<Role>,
    pub rate: f64,
    pub policy: Policy,
    pub window: u32,
}

/// E7's cells: no faults first, then role x rate x policy x window.
pub fn settings() -> Vec<Setting> {
    let mut out = vec![Setting {
        role: None,
        rate: 0.0,
        policy: Policy::Never,
        window: 20,
    }];
    for role in [Role::Hunter, Role::Gatherer] {
        for rate in RATES {
            for policy in Policy::ALL {
                for window in WINDOWS {
                    out.push(Setting {
                        role: Some(role),
                        rate,
                        policy,
                        window,
                    });
                }
            }
        }
    }
    out
}

impl Setting {
    fn cell(&self) -> FaultCell {
        let faults = self.role.map_or_else(Vec::new, |role| {
            vec![FaultSpec {
                kind: FaultKind::Kill,
                target: Target::Role(role),
                when: When::Rate {
                    rate: self.rate,
                    from: 0,
                    until: u32::MAX,
                },
                duration: None,
                phase: Cut::Observe,
            }]
        });
        FaultCell {
            settings: vec![(WINDOW_KEY.to_owned(), self.window.to_string())],
            faults,
            rejoin: self.policy.rule(),
        }
    }
}

/// One cell's statistics.
#[derive(Debug, Serialize)]
pub struct CellStats {
    #[serde(flatten)]
    pub setting: Setting,
    pub missions: usize,
    pub eta_t: f64,
    pub eta_t_ci: Computed<Interval>,
    /// Mean eta_t over the no-fault cell's.
    pub eta_t_relative: f64,
    pub gathered: f64,
    pub gathered_ci: Computed<Interval>,
    pub gathered_relative: f64,
    /// Means per mission: kills carried out, agents back, tasks a rejoined gatherer got back.
    pub kills: f64,
    pub recovered: f64,
    pub tasks_recovered: f64,
    /// Totals over the cell's missions: must all be 0.
    pub tasks_lost: u64,
    pub tasks_duplicated: u64,
    pub invariant_breaks: u64,
}

/// E7's summary.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub experiment: &'static str,
    pub id: &'static str,
    pub seeds: SeedRange,
    pub overrides: Vec<String>,
    pub backoff_ticks: u32,
    pub cells: Vec<CellStats>,
    /// Over every mission: the tasks lost or counted twice and the ticks the invariant broke.
    pub tasks_lost: u64,
    pub tasks_duplicated: u64,
    pub invariant_breaks: u64,
}

const HEADER: [&str; 16] = [
    "cell",
    "seed",
    "role",
    "rate",
    "policy",
    "recovery_window",
    "eta_t",
    "gathered",
    "kills",
    "detected",
    "recovered",
    "tasks_recovered",
    "tasks_total",
    "tasks_lost",
    "tasks_duplicated",
    "invariant_breaks",
];

/// The per-mission table.
pub fn table(settings: &[Setting], runs: &[Run]) -> Table {
    let rows = runs
        .iter()
        .map(|r| {
            let s = &settings[r.cell];
            let f = &r.report.faults;
            let t = &r.report.tasks;
            let back: u32 = f.recoveries.iter().map(|x| x.tasks_recovered).sum();
            vec![
                r.cell.to_string(),
                r.seed.to_string(),
                s.role.map_or("none".into(), |r| r.name().to_owned()),
                num(s.rate),
                s.policy.name().to_owned(),
                s.window.to_string(),
                num(r.report.mission.eta_t),
                r.report.mission.gathered.to_string(),
                f.injected.to_string(),
                f.detected.to_string(),
                f.recovered.to_string(),
                back.to_string(),
                t.total.to_string(),
                t.lost.to_string(),
                t.duplicated.to_string(),
                t.invariant_breaks.to_string(),
            ]
        })
        .collect();
    Table {
        name: NAME.to_owned(),
        header: HEADER.iter().map(|h| h.to_string()).collect(),
        rows,
        keys: 2,
    }
}

fn mean(v: &[f64]) -> f64 {
    stats::describe(v).mean
}

/// E7's statistics from its per-mission table.
pub fn summarize(
    settings: &[Setting],
    table: &Table,
    seeds: SeedRange,
    overrides: &[String],
) -> Result<Stats, LabError> {
    let mut cells = Vec::new();
    let mut base = (f64::NAN, f64::NAN);
    for (cell, rows) in crate::experiments::cells_of(table)? {
        let col = |name: &str| table.f64s(name, &rows);
        let total =
            |name: &str| -> Result<u64, LabError> { Ok(col(name)?.iter().sum::<f64>() as u64) };
        let (eta, gathered) = (col("eta_t")?, col("gathered")?);
        if cell == 0 {
            base = (mean(&eta), mean(&gathered));
        }
        cells.push(CellStats {
            setting: settings[cell as usize],
            missions: rows.len(),
            eta_t: mean(&eta),
            eta_t_ci: stats::mean_ci(&eta, 0.95).into(),
            eta_t_relative: mean(&eta) / base.0,
            gathered: mean(&gathered),
            gathered_ci: stats::mean_ci(&gathered, 0.95).into(),
            gathered_relative: mean(&gathered) / base.1,
            kills: mean(&col("kills")?),
            recovered: mean(&col("recovered")?),
            tasks_recovered: mean(&col("tasks_recovered")?),
            tasks_lost: total("tasks_lost")?,
            tasks_duplicated: total("tasks_duplicated")?,
            invariant_breaks: total("invariant_breaks")?,
        });
    }
    Ok(Stats {
        experiment: NAME,
        id: "E7",
        seeds,
        overrides: overrides.to_vec(),
        backoff_ticks: BACKOFF,
        tasks_lost: cells.iter().map(|c| c.tasks_lost).sum(),
        tasks_duplicated: cells.iter().map(|c| c.tasks_duplicated).sum(),
        invariant_breaks: cells.iter().map(|c| c.invariant_breaks).sum(),
        cells,
    })
}

/// What `hgmp experiment faults` takes.
#[derive(Clone, Debug)]
pub struct Options {
    pub config: Option<std::path::PathBuf>,
    pub overrides: Vec<String>,
    pub seeds: SeedRange,
}

/// Run E7 on `jobs` threads: `faults.csv`, `faults.json` and the figure's PNG and SVG.
pub fn run(
    options: &Options,
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Files, LabError> {
    if let Some(o) = options
        .overrides
        .iter()
        .find(|o| crate::plan::override_key(o) == WINDOW_KEY)
    {
        return Err(LabError::Conflict {
            key: crate::plan::override_key(o).to_owned(),
            experiment: "faults (E7)".into(),
        });
    }
    let settings = settings();
    let sweep = Sweep {
        config: options.config.clone(),
        overrides: options.overrides.clone(),
        cells: settings.iter().map(Setting::cell).collect(),
        seeds: options.seeds,
    };
    let runs = sweep.run(jobs, on_progress)?;
    let table = table(&settings, &runs);
    let stats = summarize(&settings, &table, options.seeds, &options.overrides)?;
    let json = serde_json::to_string_pretty(&stats).expect("statistics always serialise");
    let mut files: Files = vec![
        (format!("{NAME}.csv"), table.to_csv().into_bytes()),
        (format!("{NAME}.json"), (json + "\n").into_bytes()),
    ];
    files.extend(crate::figures::render(
        NAME,
        &figure::Loss { stats: &stats },
    )?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_has_the_baseline_first_and_every_combination() {
        let s = settings();
        assert_eq!(
            s.len(),
            1 + 2 * RATES.len() * Policy::ALL.len() * WINDOWS.len()
        );
        assert_eq!(s[0].role, None);
        assert!(s[0].cell().faults.is_empty());
        let c = s[1].cell();
        assert_eq!(c.faults.len(), 1);
        assert!(!c.rejoin.restart);
        assert!(s.iter().any(|x| x.policy == Policy::Backoff
            && x.cell().rejoin.backoff_ticks == BACKOFF
            && x.cell().rejoin.restart));
    }
}
