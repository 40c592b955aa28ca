//! From the command line's options to the missions of an experiment: the config with the user's
//! overrides, each cell's values on top, each seed of the (shard's) range; and the settings that
//! the summary records (and that shards must share to be merged).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use hgmp_model::params::Params;
use serde::{Deserialize, Serialize};

use crate::error::LabError;
use crate::experiments::{Cell, Experiment, baselines, comms};
use crate::runner::{Faults, Mission, Source};
use crate::seeds::{SeedRange, Shard};

/// What the user asked for, for every selected experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The config file; `None`: the paper's defaults.
    pub config: Option<PathBuf>,
    /// `--set KEY=VALUE`, applied to every mission.
    pub overrides: Vec<String>,
    /// Seeds of each setup of E1, E4 and E5 (`--missions N`: 0..N).
    pub seeds: SeedRange,
    /// Seeds of each cell of E2 and E3 (`--cells N`: 0..N).
    pub cell_seeds: SeedRange,
    /// Run only this slice of the seeds.
    pub shard: Option<Shard>,
    /// Degree of the E2/E3 surface fit.
    pub degree: u32,
    /// E4's D0 as a fraction of mu_1.
    pub d0: f64,
    /// E6's cells (`--full-grid`: the full factorial).
    pub grid: comms::Grid,
    /// E8's levels (`--allocators`, `--maps`, `--networks`, `--faults`).
    pub baselines: baselines::Choice,
    /// The memory the missions run at once may take (`--max-memory`); `None`: unchecked.
    pub memory: Option<MemoryBudget>,
}

/// The memory budget of a run: each cell's mission, times the missions run at once, must fit,
/// checked (`Params::memory_estimate`) before its world is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryBudget {
    pub bytes: u64,
    /// Missions run at once (`--jobs`).
    pub jobs: usize,
    /// Missions run as processes (`--transport ipc`), each with its world and agent processes.
    pub processes: bool,
}

impl Options {
    /// The options with the issues' defaults: paper config, 200 missions, 20 per cell, degree
    /// 3, D0 = 0.7 mu_1, E6 on the cross of its axes.
    pub fn new(config: Option<PathBuf>) -> Self {
        Options {
            config,
            overrides: Vec::new(),
            seeds: SeedRange { start: 0, end: 200 },
            cell_seeds: SeedRange { start: 0, end: 20 },
            shard: None,
            degree: 3,
            d0: 0.7,
            grid: comms::Grid::Cross,
            baselines: baselines::Choice::default(),
            memory: None,
        }
    }
}

/// The settings a summary records: what decides its results besides the config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// The config file as given (`null`: the paper's defaults).
    pub config: Option<String>,
    pub overrides: Vec<String>,
    /// The seeds of every cell (of the whole run, also in a shard's summary).
    pub seeds: SeedRange,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degree: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d0: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<comms::Grid>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baselines: Option<baselines::Choice>,
}

/// Which slice a shard ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    pub index: u32,
    pub count: u32,
    pub seeds: SeedRange,
}

/// An experiment ready to run.
#[derive(Debug)]
pub struct Plan {
    pub experiment: Experiment,
    pub settings: RunSettings,
    pub shard: Option<ShardInfo>,
    /// The config with the user's overrides, before the cells' values.
    pub base: Params,
    pub cells: Vec<Cell>,
    /// By cell, then seed.
    pub missions: Vec<Mission>,
}

pub(crate) fn load(config: Option<&Path>, overrides: &[String]) -> Result<Params, LabError> {
    Ok(match config {
        Some(path) => hgmp_config::load(path, overrides)?,
        None => hgmp_config::parse("", Path::new("."), overrides)?,
    })
}

/// The key of a `KEY=VALUE` override, as the config reads it.
pub(crate) fn override_key(text: &str) -> &str {
    text.split_once('=').map_or(text, |(k, _)| k).trim()
}

/// Plan `experiment` with `options`: every mission of its cells and (shard's) seeds.
pub fn plan(experiment: Experiment, options: &Options) -> Result<Plan, LabError> {
    check_options(experiment, options)?;
    let seeds = if experiment.is_sweep() {
        options.cell_seeds
    } else {
        options.seeds
    };
    let (run_seeds, shard) = match options.shard {
        Some(s) => {
            let r = seeds.shard(s)?;
            let info = ShardInfo {
                index: s.index,
                count: s.count,
                seeds: r,
            };
            (r, Some(info))
        }
        None => (seeds, None),
    };
    let config = options.config.as_deref();
    let base = load(config, &options.overrides)?;
    let cells = experiment.cells(&base, options);
    let count = run_seeds.len().saturating_mul(cells.len() as u64);
    let mut missions = Vec::new();
    for (i, cell) in cells.iter().enumerate() {
        let mut overrides = options.overrides.clone();
        overrides.extend(cell.overrides());
        let mut params = load(config, &overrides)?;
        params.seed = run_seeds.start;
        let what = || format!("{} cell {i} ({})", experiment.name(), describe(cell));
        check_memory(&params, options.memory, count, what)?;
        hgmp_model::world::World::new(&params).map_err(|source| LabError::World {
            what: what(),
            source,
        })?;
        let faults = faults(cell, &params)?.map(Arc::new);
        let params = Arc::new(params);
        let source = Arc::new(Source {
            config: options.config.clone(),
            overrides,
        });
        for seed in run_seeds.iter() {
            missions.push(Mission {
                cell: i,
                seed,
                params: Arc::clone(&params),
                source: Arc::clone(&source),
                watch: experiment.watches(),
                faults: faults.clone(),
            });
        }
    }
    let settings = RunSettings {
        config: options.config.as_ref().map(|p| p.display().to_string()),
        overrides: options.overrides.clone(),
        seeds,
        degree: experiment.has_fit().then_some(options.degree),
        d0: (experiment == Experiment::Queue).then_some(options.d0),
        grid: (experiment == Experiment::Comms).then_some(options.grid),
        baselines: (experiment == Experiment::Baselines).then(|| options.baselines.clone()),
    };
    Ok(Plan {
        experiment,
        settings,
        shard,
        base,
        cells,
        missions,
    })
}

/// The options an experiment refuses: an override of a key it sweeps (or of the seed), a fit's
/// degree above 10, a d0 that is not a number.
fn check_options(experiment: Experiment, options: &Options) -> Result<(), LabError> {
    for o in &options.overrides {
        let key = override_key(o);
        if key == "mission.seed" || experiment.swept_keys().contains(&key) {
            return Err(LabError::Conflict {
                key: key.to_owned(),
                experiment: format!("{} ({})", experiment.name(), experiment.id()),
            });
        }
    }
    if experiment.has_fit() && options.degree > 10 {
        return Err(LabError::BadOption(format!(
            "--degree {}: at most 10",
            options.degree
        )));
    }
    if !options.d0.is_finite() {
        return Err(LabError::BadOption(format!(
            "--d0 {}: not a finite number",
            options.d0
        )));
    }
    Ok(())
}

/// Whether `missions` missions like `params`, as many at once as the budget's jobs, fit in its
/// memory budget (none: no check).
fn check_memory(
    params: &Params,
    budget: Option<MemoryBudget>,
    missions: u64,
    what: impl Fn() -> String,
) -> Result<(), LabError> {
    let Some(b) = budget else {
        return Ok(());
    };
    let e = params.memory_estimate();
    let each = if b.processes {
        e.processes()
    } else {
        e.in_process()
    };
    let at_once = (b.jobs as u64).clamp(1, missions.max(1)) as usize;
    if each.saturating_mul(at_once as u64) > b.bytes {
        return Err(LabError::Memory {
            what: what(),
            each,
            at_once,
            budget: b.bytes,
        });
    }
    Ok(())
}

/// A cell's faults, parsed and checked against its mission (`None`: it has none).
fn faults(cell: &Cell, params: &Params) -> Result<Option<Faults>, LabError> {
    let Some(policy) = &cell.restart else {
        return Ok(None);
    };
    let mut restart = hgmp_config::faults::Restart::default();
    restart.default.mode = hgmp_config::faults::RestartMode::from_name(policy)
        .ok_or_else(|| LabError::BadOption(format!("restart policy `{policy}`: not a policy")))?;
    let specs = cell
        .faults
        .iter()
        .map(|t| {
            hgmp_config::faults::parse_fault_for(t, params).map_err(|e| {
                LabError::BadOption(format!("{e} (`--faults none` leaves the faults out)"))
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(Some(Faults {
        texts: cell.faults.clone(),
        specs,
        policy: policy.clone(),
        restart,
    }))
}

fn describe(cell: &Cell) -> String {
    if cell.settings.is_empty() {
        return "the config as given".into();
    }
    cell.overrides().collect::<Vec<_>>().join(", ")
}
