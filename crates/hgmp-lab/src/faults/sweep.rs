//! A sweep over a grid of (config overrides x fault schedule x restart rule) cells and seeds,
//! each mission run in-process with its faults played at their ticks (the same plan the
//! multi-process launcher would play). Any experiment that varies faults can call it; results
//! come back in the order of the cells, then the seeds, whatever the number of threads.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use hgmp_model::fault_plan::{FaultPlan, RejoinRule};
use hgmp_model::faults::{FaultSpec, schedule};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use rayon::prelude::*;

use crate::error::LabError;
use crate::runner::Progress;
use crate::seeds::SeedRange;

/// One cell of a sweep: config values on top of the base, the faults of every mission (drawn
/// from each mission's seed) and how lost agents are restarted.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultCell {
    /// Config keys and values (as `--set` text).
    pub settings: Vec<(String, String)>,
    pub faults: Vec<FaultSpec>,
    pub rejoin: RejoinRule,
}

/// A grid of cells, each run with every seed of `seeds`.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The config file; `None`: the paper's defaults.
    pub config: Option<PathBuf>,
    /// Overrides of every mission, before each cell's settings.
    pub overrides: Vec<String>,
    pub cells: Vec<FaultCell>,
    pub seeds: SeedRange,
}

/// One mission's result: the index of its cell, its seed and its report.
#[derive(Clone, Debug)]
pub struct Run {
    pub cell: usize,
    pub seed: u64,
    pub report: Report,
}

impl Sweep {
    /// Every cell's parameters (all config errors come out here, before anything runs).
    pub fn params(&self) -> Result<Vec<Params>, LabError> {
        self.cells
            .iter()
            .map(|c| {
                let mut o = self.overrides.clone();
                o.extend(c.settings.iter().map(|(k, v)| format!("{k}={v}")));
                crate::plan::load(self.config.as_deref(), &o)
            })
            .collect()
    }

    /// Run every (cell, seed) on `jobs` threads; the runs by cell, then seed.
    pub fn run(
        &self,
        jobs: usize,
        on_progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Vec<Run>, LabError> {
        let params = self.params()?;
        let work: Vec<(usize, u64)> = (0..self.cells.len())
            .flat_map(|c| (self.seeds.start..self.seeds.end).map(move |s| (c, s)))
            .collect();
        let total = work.len();
        let done = AtomicUsize::new(0);
        on_progress(Progress { done: 0, total });
        crate::runner::pool(jobs)?.install(|| {
            work.par_iter()
                .map(|&(cell, seed)| {
                    let mut p = params[cell].clone();
                    p.seed = seed;
                    let report =
                        mission(&p, &self.cells[cell]).map_err(|source| LabError::Mission {
                            what: format!("faulted mission of cell {cell} with seed {seed}"),
                            source,
                        })?;
                    let done = done.fetch_add(1, Ordering::Relaxed) + 1;
                    on_progress(Progress { done, total });
                    Ok(Run { cell, seed, report })
                })
                .collect()
        })
    }
}

/// The fault plan of `cell` for a mission of `p` (its seed draws the schedule), as
/// `hgmp_config::faults::plan` makes it for `hgmp run`.
pub fn plan(p: &Params, cell: &FaultCell) -> FaultPlan {
    let team = p.agents();
    let events = schedule(&cell.faults, &team, p.iterations, p.seed);
    FaultPlan::new(&team, events, p.iterations, |_| cell.rejoin)
}

/// One mission of `p` with `cell`'s faults; the task invariant is checked every tick.
pub fn mission(p: &Params, cell: &FaultCell) -> Result<Report, hgmp_engine::EngineError> {
    hgmp_engine::run_inproc_faulted(p, plan(p, cell), |_| {})
}
