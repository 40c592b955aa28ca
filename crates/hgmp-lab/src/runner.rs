//! Runs a list of missions in parallel on a rayon pool of `jobs` threads. Results come back in
//! the order of the list (the plans list them by cell, then seed) whatever `jobs` is; identical
//! missions (same parameters and seed, e.g. E1 and E4's q_max = 4) are run once. A mission that
//! asks for it is watched tick by tick for its tasks' times (`gathers`), and one with faults
//! plays them as events of the model (the schedule drawn from its seed).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use hgmp_config::faults::Restart;
use hgmp_model::fault_plan::FaultPlan;
use hgmp_model::faults::FaultSpec;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use rayon::prelude::*;

use crate::error::LabError;
use crate::gathers::{GatherTimes, Watcher};

/// One mission of an experiment: its cell (index into the experiment's cells), its seed, the
/// cell's parameters (shared by the cell's missions; their own seed is ignored) and where they
/// come from (so that another process can load the same parameters).
#[derive(Clone, Debug)]
pub struct Mission {
    pub cell: usize,
    pub seed: u64,
    pub params: Arc<Params>,
    pub source: Arc<Source>,
    /// Watch the world for the gathered tasks' times (in-process only).
    pub watch: bool,
    /// The faults its cell plays (`None`: none).
    pub faults: Option<Arc<Faults>>,
}

/// A cell's faults: as `--fault` text (what `distinct` and `hgmp run` read), parsed and checked
/// against the cell's mission, and the restart policy of every agent.
#[derive(Clone, Debug, PartialEq)]
pub struct Faults {
    pub texts: Vec<String>,
    pub specs: Vec<FaultSpec>,
    /// `never`, `on-failure` or `always`.
    pub policy: String,
    pub restart: Restart,
}

impl Faults {
    /// The plan of a mission with `params` (seed included): the schedule drawn from its seed, as
    /// `hgmp run` and the launcher draw it.
    pub fn plan(&self, params: &Params) -> FaultPlan {
        let team = params.agents();
        let schedule =
            hgmp_model::faults::schedule(&self.specs, &team, params.iterations, params.seed);
        FaultPlan::new(&team, schedule, params.iterations, |id| {
            self.restart.rejoin_rule(id)
        })
    }
}

/// What a mission gives: its report, and its tasks' times if it was watched.
#[derive(Clone, Debug)]
pub struct Ran {
    pub report: Report,
    pub gathers: Option<GatherTimes>,
}

impl From<Report> for Ran {
    fn from(report: Report) -> Self {
        Ran {
            report,
            gathers: None,
        }
    }
}

/// The config file and overrides that give a cell's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// `None`: the paper's defaults.
    pub config: Option<PathBuf>,
    /// The user's `--set` overrides, then the cell's values.
    pub overrides: Vec<String>,
}

impl Mission {
    /// The parameters of this mission: the cell's, with its seed.
    pub fn params(&self) -> Params {
        let mut p = (*self.params).clone();
        p.seed = self.seed;
        p
    }

    /// The overrides that give this mission's parameters from `source.config`, seed included.
    pub fn overrides(&self) -> Vec<String> {
        let mut o = self.source.overrides.clone();
        o.push(format!("mission.seed={}", self.seed));
        o
    }
}

/// How one mission is run: in this process by default, or by a caller's runtime (the
/// multi-process one, for `--transport ipc`). Called from the worker threads.
/// A runtime that cannot watch the world gives `Ran::from(report)`.
pub type Exec<'a> = &'a (dyn Fn(&Mission) -> Result<Ran, LabError> + Sync);

/// Run a mission with the in-process engine, watched if it asks for it.
pub fn inproc(m: &Mission) -> Result<Ran, LabError> {
    let error = |source| LabError::Mission {
        what: format!("mission of cell {} with seed {}", m.cell, m.seed),
        source,
    };
    let params = m.params();
    let mut watcher = m.watch.then(Watcher::default);
    let on_tick = |w: &hgmp_model::world::World| {
        if let Some(watcher) = watcher.as_mut() {
            watcher.after_tick(w);
        }
    };
    let report = match (&m.faults, m.watch) {
        (Some(f), _) => hgmp_engine::run_inproc_faulted(&params, f.plan(&params), on_tick),
        (None, true) => hgmp_engine::run_inproc_observed(&params, on_tick),
        (None, false) => hgmp_engine::run_inproc(&params),
    }
    .map_err(error)?;
    Ok(Ran {
        report,
        gathers: watcher.map(|w| w.times()),
    })
}

/// How far a run is: `done` of `total` distinct missions finished.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    pub done: usize,
    pub total: usize,
}

/// The distinct missions of `missions` (by the cell's parameters, the seed, whether it is
/// watched and its faults), in order of first appearance, and the index into them of each
/// mission.
pub fn distinct(missions: &[Mission]) -> (Vec<usize>, Vec<&Mission>) {
    // The BTreeMaps keep this stable.
    let mut texts: BTreeMap<*const Params, String> = BTreeMap::new();
    let mut seen: BTreeMap<(String, u64, bool, String), usize> = BTreeMap::new();
    let mut unique: Vec<&Mission> = Vec::new();
    let slots: Vec<usize> = missions
        .iter()
        .map(|m| {
            let text = texts.entry(Arc::as_ptr(&m.params)).or_insert_with(|| {
                let mut p = (*m.params).clone();
                p.seed = 0;
                serde_json::to_string(&p).expect("parameters always serialise")
            });
            let faults = m
                .faults
                .as_ref()
                .map_or(String::new(), |f| format!("{:?} {}", f.texts, f.policy));
            *seen
                .entry((text.clone(), m.seed, m.watch, faults))
                .or_insert_with(|| {
                    unique.push(m);
                    unique.len() - 1
                })
        })
        .collect();
    (slots, unique)
}

/// A pool of `jobs` threads (at least one) for an experiment's missions.
pub(crate) fn pool(jobs: usize) -> Result<rayon::ThreadPool, LabError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| LabError::Threads {
            jobs,
            reason: e.to_string(),
        })
}

/// Run `missions` on `jobs` threads; the reports in the order of `missions`. `on_progress` is
/// called (from the worker threads) once before the first mission and after each one.
pub fn run(
    missions: &[Mission],
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
    exec: Exec<'_>,
) -> Result<Vec<Ran>, LabError> {
    let (slots, unique) = distinct(missions);
    let total = unique.len();
    let done = AtomicUsize::new(0);
    on_progress(Progress { done: 0, total });
    let reports: Vec<Ran> = pool(jobs)?.install(|| {
        unique
            .par_iter()
            .map(|m| {
                let report = exec(m)?;
                let done = done.fetch_add(1, Ordering::Relaxed) + 1;
                on_progress(Progress { done, total });
                Ok(report)
            })
            .collect::<Result<_, LabError>>()
    })?;
    Ok(slots.into_iter().map(|i| reports[i].clone()).collect())
}
