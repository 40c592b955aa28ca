//! `hgmp experiment faults` (E7, beyond the paper): what losing agents does to the scheme.
//! Hunters or gatherers are killed at random ticks at a per-tick rate; lost agents are never
//! restarted, restarted at once, or restarted after a backoff; a lost gatherer's tasks wait a
//! short or a long recovery window. Each cell's eta_t and tasks gathered get means with 95%
//! Student-t intervals and a paired comparison with the cell without faults, beside the faults
//! played and what became of the tasks (none lost). Runs shard and merge as the other sweeps.

mod figure;
pub mod summary;
pub mod sweep;

use std::path::PathBuf;

use hgmp_model::fault_plan::RejoinRule;
use hgmp_model::faults::{Cut, FaultKind, FaultSpec, Target, When};
use hgmp_model::messages::Role;
use serde::Serialize;

use crate::error::LabError;
use crate::output::{self, Files};
use crate::plan::{RunSettings, ShardInfo};
use crate::runner::Progress;
use crate::seeds::{SeedRange, Shard};
use crate::table::Table;
pub use summary::{CellStats, HEADER, Paired, Stats, summarize, table};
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

/// What `hgmp experiment faults` takes.
#[derive(Clone, Debug)]
pub struct Options {
    pub config: Option<std::path::PathBuf>,
    pub overrides: Vec<String>,
    /// The seeds of every cell (of the whole run, also for a shard).
    pub seeds: SeedRange,
    /// Run only this slice of the seeds (`--shard I/N`); join with [`merge`].
    pub shard: Option<Shard>,
}

const NOTES: &[&str] = &[
    "each cell runs the same seeds; a faulted cell's `paired` entries compare it with cell 0 \
     (no faults) seed by seed: two-sided paired t-test at 0.05, the mean difference with its 95% \
     t interval",
    "the faults of a mission are drawn from its seed, as `hgmp run` and the launcher draw them",
    "a statistic that cannot be computed is {\"unavailable\": reason}",
];

/// Run E7 (or the shard of it that `options` asks for) on `jobs` threads: `faults.csv`,
/// `faults.json` and, for a whole run, the figure's PNG and SVG.
pub fn run(
    options: &Options,
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Files, LabError> {
    for o in &options.overrides {
        let key = crate::plan::override_key(o);
        if key == WINDOW_KEY || key == "mission.seed" {
            return Err(LabError::Conflict {
                key: key.to_owned(),
                experiment: "faults (E7)".into(),
            });
        }
    }
    let shard = match options.shard {
        Some(s) => Some(ShardInfo {
            index: s.index,
            count: s.count,
            seeds: options.seeds.shard(s)?,
        }),
        None => None,
    };
    let base = crate::plan::load(options.config.as_deref(), &options.overrides)?;
    let settings = settings();
    let sweep = Sweep {
        config: options.config.clone(),
        overrides: options.overrides.clone(),
        cells: settings.iter().map(Setting::cell).collect(),
        seeds: shard.map_or(options.seeds, |s| s.seeds),
    };
    let runs = sweep.run(jobs, on_progress)?;
    let run = RunSettings {
        config: options.config.as_ref().map(|p| p.display().to_string()),
        overrides: options.overrides.clone(),
        seeds: options.seeds,
        degree: None,
        d0: None,
        grid: None,
        baselines: None,
    };
    let base = serde_json::to_value(&base).expect("parameters always serialise");
    render(&run, shard, &base, &summary::table(&settings, &runs))
}

/// The files of a run or shard from its table: the CSV, the summary, and for a whole run the
/// figure. A merge renders the joined table the same way, so it writes the bytes of one run.
fn render(
    run: &RunSettings,
    shard: Option<ShardInfo>,
    base_config: &serde_json::Value,
    table: &Table,
) -> Result<Files, LabError> {
    let stats = summary::summarize(&settings(), table)?;
    let mut files: Files = vec![(format!("{NAME}.csv"), table.to_csv().into_bytes())];
    let figures = match shard {
        None => crate::figures::render(NAME, &figure::Loss { stats: &stats })?,
        Some(_) => Files::new(),
    };
    let summary = output::SummaryOut {
        experiment: NAME,
        id: "E7",
        hgmp_version: env!("CARGO_PKG_VERSION"),
        settings: run,
        shard,
        missions: table.rows.len(),
        files: std::iter::once(format!("{NAME}.csv"))
            .chain(std::iter::once(format!("{NAME}.json")))
            .chain(figures.iter().map(|f| f.0.clone()))
            .collect(),
        notes: NOTES,
        statistics: &stats,
        base_config,
    };
    let json = serde_json::to_string_pretty(&summary).expect("statistics always serialise");
    files.push((format!("{NAME}.json"), (json + "\n").into_bytes()));
    files.extend(figures);
    Ok(files)
}

/// The files of the whole E7 run whose shards' outputs are in `dirs` (`None`: no directory
/// holds a `faults.json`): the shards must be 1..N of one run, each once.
pub fn merge(dirs: &[PathBuf]) -> Result<Option<Files>, LabError> {
    let found: Vec<&PathBuf> = dirs
        .iter()
        .filter(|d| d.join(format!("{NAME}.json")).is_file())
        .collect();
    if found.is_empty() {
        return Ok(None);
    }
    let shards = output::read_shards(NAME, &found)?;
    let table = output::join_tables(NAME, 2, &shards)?;
    if table.header != HEADER {
        return Err(LabError::Merge(format!(
            "{NAME}: the columns of {}'s {NAME}.csv are not E7's",
            shards[0].dir.display()
        )));
    }
    let s = &shards[0];
    render(&s.settings, None, &s.base_config, &table).map(Some)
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
