//! The experiments of SPEC section 11 (E1-E5), E6 (section 12's network), E7 (agent loss), E8
//! (the allocators) and the robustness of the paper's claims to the SPEC's alternative readings:
//! plan the missions of each, run them in parallel, write one CSV row per mission and a JSON
//! summary of the statistics; merge shards' outputs into the files of one run. Missions are pure
//! functions of their parameters, so outputs are too.
#![forbid(unsafe_code)]

pub mod bootstrap;
pub mod error;
pub mod experiments;
pub mod exploration;
pub mod faults;
pub mod figures;
pub mod fit;
pub mod gathers;
pub mod output;
pub mod paired;
pub mod plan;
pub mod report;
pub mod robustness;
pub mod runner;
pub mod seeds;
pub mod stats;
pub mod table;

use std::path::{Path, PathBuf};

pub use error::LabError;
pub use experiments::Experiment;
pub use output::Files;
pub use plan::{MemoryBudget, Options};
pub use runner::{Mission, Progress, Ran};
pub use seeds::{SeedRange, Shard};

/// What a run or a merge gives: each experiment's files, `report.md` (the paper's claims
/// beside this run's values) when the five experiments are all there and the run is whole, the
/// robustness run's files (names with their folder, `robustness/...`) and E7's (`faults.*`).
#[derive(Debug, Default, PartialEq)]
pub struct Results {
    pub experiments: Vec<(Experiment, Files)>,
    pub report: Option<String>,
    pub robustness: Files,
    pub faults: Files,
}

impl Results {
    /// The files of `e`, if it ran.
    pub fn files(&self, e: Experiment) -> Option<&Files> {
        self.experiments.iter().find(|r| r.0 == e).map(|r| &r.1)
    }
}

/// The results of rendered outcomes, with the report when all five are whole runs.
fn results(outcomes: &[output::Outcome]) -> Result<Results, LabError> {
    let mut experiments = Vec::new();
    let mut stats = Vec::new();
    for o in outcomes {
        let (files, s) = output::render(o)?;
        experiments.push((o.experiment, files));
        stats.push((o.experiment, s, &o.settings, o.tables[0].rows.len()));
    }
    let all = Experiment::ALL
        .iter()
        .all(|e| outcomes.iter().any(|o| o.experiment == *e));
    let whole = outcomes.iter().all(|o| o.shard.is_none());
    let report = (all && whole).then(|| {
        let refs: Vec<_> = stats.iter().map(|s| (s.0, &s.1, s.2, s.3)).collect();
        report::render(&refs)
    });
    Ok(Results {
        experiments,
        report,
        robustness: Files::new(),
        faults: Files::new(),
    })
}

/// Plan every experiment of `experiments` (all input errors come out here, before anything
/// runs), run all their missions together on `jobs` threads, and render each one's files.
pub fn run(
    experiments: &[Experiment],
    options: &Options,
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Results, LabError> {
    run_with(experiments, options, jobs, on_progress, &runner::inproc)
}

/// As [`run`], each mission run by `exec` (e.g. as real processes; the results must not change).
pub fn run_with(
    experiments: &[Experiment],
    options: &Options,
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
    exec: runner::Exec<'_>,
) -> Result<Results, LabError> {
    let plans: Vec<plan::Plan> = experiments
        .iter()
        .map(|&e| plan::plan(e, options))
        .collect::<Result<_, _>>()?;
    let missions: Vec<runner::Mission> = plans
        .iter()
        .flat_map(|p| p.missions.iter().cloned())
        .collect();
    let mut reports = runner::run(&missions, jobs, on_progress, exec)?.into_iter();
    let mut outcomes = Vec::new();
    for p in &plans {
        let mine: Vec<_> = reports.by_ref().take(p.missions.len()).collect();
        outcomes.push(output::outcome(p, &mine));
    }
    results(&outcomes)
}

/// Merge the shards' outputs in `dirs` into the files of whole runs (experiments', a
/// robustness run's and E7's).
pub fn merge(dirs: &[PathBuf]) -> Result<Results, LabError> {
    let outcomes = output::merge(dirs)?;
    let robust = robustness::merge(dirs)?;
    let faults = faults::merge(dirs)?;
    if outcomes.is_empty() && robust.is_none() && faults.is_none() {
        let names: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        return Err(LabError::Merge(format!(
            "no experiment summary (fairness.json, queue.json, robustness.json, faults.json, \
             ...) in {}",
            names.join(", ")
        )));
    }
    let mut r = results(&outcomes)?;
    r.robustness = robust.unwrap_or_default();
    r.faults = faults.unwrap_or_default();
    Ok(r)
}

/// Write every experiment's files, and `report.md` if there is one, into `dir`; the paths
/// written.
pub fn write(dir: &Path, results: &Results) -> Result<Vec<PathBuf>, LabError> {
    let mut paths = Vec::new();
    for (_, files) in &results.experiments {
        paths.extend(output::write(dir, files)?);
    }
    if let Some(report) = &results.report {
        paths.extend(output::write(
            dir,
            &vec![("report.md".to_owned(), report.clone().into_bytes())],
        )?);
    }
    paths.extend(output::write(dir, &results.robustness)?);
    paths.extend(output::write(dir, &results.faults)?);
    Ok(paths)
}
