//! The experiments of SPEC section 11 (E1-E5): plan the missions of each, run them in parallel,
//! write one CSV row per mission and a JSON summary of the statistics; merge shards' outputs into
//! the files of one run. Missions are pure functions of their parameters, so outputs are too.
#![forbid(unsafe_code)]

pub mod error;
pub mod experiments;
pub mod figures;
pub mod fit;
pub mod output;
pub mod plan;
pub mod runner;
pub mod seeds;
pub mod stats;
pub mod table;

use std::path::{Path, PathBuf};

pub use error::LabError;
pub use experiments::Experiment;
pub use output::Files;
pub use plan::Options;
pub use runner::Progress;
pub use seeds::{SeedRange, Shard};

/// Plan every experiment of `experiments` (all input errors come out here, before anything
/// runs), run all their missions together on `jobs` threads, and render each one's files.
pub fn run(
    experiments: &[Experiment],
    options: &Options,
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<(Experiment, Files)>, LabError> {
    let plans: Vec<plan::Plan> = experiments
        .iter()
        .map(|&e| plan::plan(e, options))
        .collect::<Result<_, _>>()?;
    let missions: Vec<runner::Mission> = plans
        .iter()
        .flat_map(|p| p.missions.iter().cloned())
        .collect();
    let mut reports = runner::run(&missions, jobs, on_progress)?.into_iter();
    let mut out = Vec::new();
    for p in &plans {
        let mine: Vec<_> = reports.by_ref().take(p.missions.len()).collect();
        out.push((p.experiment, output::render(&output::outcome(p, &mine))?));
    }
    Ok(out)
}

/// Merge the shards' outputs in `dirs` into the files of whole runs.
pub fn merge(dirs: &[PathBuf]) -> Result<Vec<(Experiment, Files)>, LabError> {
    output::merge(dirs)?
        .iter()
        .map(|o| Ok((o.experiment, output::render(o)?)))
        .collect()
}

/// Write every experiment's files into `dir`; the paths written.
pub fn write(dir: &Path, results: &[(Experiment, Files)]) -> Result<Vec<PathBuf>, LabError> {
    let mut paths = Vec::new();
    for (_, files) in results {
        paths.extend(output::write(dir, files)?);
    }
    Ok(paths)
}
