//! Runs a list of missions in parallel on a rayon pool of `jobs` threads. Results come back in
//! the order of the list (the plans list them by cell, then seed) whatever `jobs` is; identical
//! missions (same parameters and seed, e.g. E1 and E4's q_max = 4) are run once.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use rayon::prelude::*;

use crate::error::LabError;

/// One mission of an experiment: its cell (index into the experiment's cells), its seed, and
/// the cell's parameters (shared by the cell's missions; their own seed is ignored).
#[derive(Clone, Debug)]
pub struct Mission {
    pub cell: usize,
    pub seed: u64,
    pub params: Arc<Params>,
}

impl Mission {
    /// The parameters of this mission: the cell's, with its seed.
    pub fn params(&self) -> Params {
        let mut p = (*self.params).clone();
        p.seed = self.seed;
        p
    }
}

/// How far a run is: `done` of `total` distinct missions finished.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    pub done: usize,
    pub total: usize,
}

/// Run `missions` on `jobs` threads; the reports in the order of `missions`. `on_progress` is
/// called (from the worker threads) once before the first mission and after each one.
pub fn run(
    missions: &[Mission],
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<Report>, LabError> {
    // Distinct missions by the cell's parameters and the seed; the BTreeMaps keep this stable.
    let mut texts: BTreeMap<*const Params, String> = BTreeMap::new();
    let mut distinct: BTreeMap<(String, u64), usize> = BTreeMap::new();
    let mut unique: Vec<&Mission> = Vec::new();
    let slots: Vec<usize> = missions
        .iter()
        .map(|m| {
            let text = texts.entry(Arc::as_ptr(&m.params)).or_insert_with(|| {
                let mut p = (*m.params).clone();
                p.seed = 0;
                serde_json::to_string(&p).expect("parameters always serialise")
            });
            *distinct.entry((text.clone(), m.seed)).or_insert_with(|| {
                unique.push(m);
                unique.len() - 1
            })
        })
        .collect();
    let total = unique.len();
    let done = AtomicUsize::new(0);
    on_progress(Progress { done: 0, total });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| LabError::Threads {
            jobs,
            reason: e.to_string(),
        })?;
    let reports: Vec<Report> = pool.install(|| {
        unique
            .par_iter()
            .map(|m| {
                let report =
                    hgmp_engine::run_inproc(&m.params()).map_err(|source| LabError::Mission {
                        what: format!("mission of cell {} with seed {}", m.cell, m.seed),
                        source,
                    })?;
                let done = done.fetch_add(1, Ordering::Relaxed) + 1;
                on_progress(Progress { done, total });
                Ok(report)
            })
            .collect::<Result<_, LabError>>()
    })?;
    Ok(slots.into_iter().map(|i| reports[i].clone()).collect())
}
