//! Missions from Python: a config file and overrides read by the same hgmp-config functions as
//! `hgmp run`, checked as it checks them (so a bad input raises the message the CLI prints), and
//! run in-process with the GIL released, one or many on all cores.

use crate::{bad_input, pyjson};
use hgmp_config::Mission;
use hgmp_engine::EngineError;
use hgmp_engine::alloc::{AllocError, Registry};
use hgmp_model::params::Params;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What `hgmp run --transport inproc` says of a faulted mission until the engine plays faults
/// in-process: the same check, the same words.
pub const FAULTS_NEED_PROCESSES: &str =
    "faults are signals to agent processes: they need --transport ipc";

/// The whole config of `path` (none: the paper's defaults) with `overrides` applied in order,
/// as `hgmp run --config PATH --set ...` reads it.
pub fn parse(path: Option<&Path>, overrides: &[String]) -> Result<Mission, String> {
    let parsed = match path {
        Some(path) => hgmp_config::load_mission(path, overrides),
        None => hgmp_config::parse_mission("", Path::new("."), overrides),
    };
    parsed.map_err(|e| e.to_string())
}

/// The parameters of an in-process mission, checked as `hgmp run --transport inproc` checks
/// them: the config, the `--fault` lines (each against this mission), and no fault at all
/// (they need agent processes). What only a built world can tell (enough free tiles) is
/// checked when the mission's world is built, with the same message ([`check_world`]).
pub fn checked(
    path: Option<&Path>,
    overrides: &[String],
    faults: &[String],
) -> Result<Params, String> {
    let mission = parse(path, overrides)?;
    for f in faults {
        hgmp_config::faults::parse_fault_for(f, &mission.params).map_err(|e| e.to_string())?;
    }
    if !faults.is_empty() || !mission.faults.is_empty() {
        return Err(FAULTS_NEED_PROCESSES.to_string());
    }
    Ok(mission.params)
}

/// Build the world of `params` once, as `hgmp run` does before it starts anything.
pub fn check_world(params: &Params) -> Result<(), String> {
    hgmp_model::world::World::new(params)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// Whether the mission's allocator is one this package can run (the built-in ones), in the
/// words of `hgmp run` (which checks it after the world is built).
pub fn check_allocator(params: &Params) -> Result<(), String> {
    Registry::built_in().check(params).map_err(allocator_error)
}

fn allocator_error(e: AllocError) -> String {
    format!("allocator: {e}")
}

/// One mission to its end, as `hgmp run --transport inproc` runs it (the task-state invariant
/// checked at every tick): the report as `--json` writes it. A world that cannot be built or
/// an allocator not known here says so in the words of [`check_world`] and [`check_allocator`].
fn run_one(params: &Params) -> Result<String, String> {
    let report = hgmp_engine::run_inproc_observed(params, |_| {}).map_err(|e| match e {
        EngineError::Alloc(e) => allocator_error(e),
        e => e.to_string(),
    })?;
    Ok(compact_json(params, &report))
}

/// The JSON of `hgmp run --json` (the same fields, names and order), without its indentation:
/// a third of the text for Python's `json.loads` to read.
pub fn compact_json(params: &Params, report: &hgmp_model::metrics::Report) -> String {
    use hgmp_engine::output::{JsonReport, REPORT_VERSION};
    let j = JsonReport {
        report_version: REPORT_VERSION,
        hgmp_version: env!("CARGO_PKG_VERSION"),
        complete: report.complete,
        degraded: &report.degraded,
        config: params,
        mission: &report.mission,
        tasks: &report.tasks,
        faults: &report.faults,
        agents: &report.agents,
    };
    serde_json::to_string(&j).expect("a report always serialises")
}

/// `hgmp.run`: the mission's report, the objects `json.loads` makes of `hgmp run --json`.
#[pyfunction]
#[pyo3(signature = (config, overrides, faults))]
pub fn run<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    overrides: Vec<String>,
    faults: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let params = checked(config.as_deref(), &overrides, &faults).map_err(bad_input)?;
    let text = py.detach(|| run_one(&params)).map_err(bad_input)?;
    pyjson::loads(py, &text)
}

/// Check a mission as `hgmp.run` would, without running it.
#[pyfunction]
#[pyo3(signature = (config, overrides))]
pub fn check(config: Option<PathBuf>, overrides: Vec<String>) -> PyResult<()> {
    let params = checked(config.as_deref(), &overrides, &[]).map_err(bad_input)?;
    check_world(&params).map_err(bad_input)?;
    check_allocator(&params).map_err(bad_input)
}

/// `hgmp.sweep`'s missions: one per entry of `runs` (its overrides, after the common ones),
/// all read before any runs (`hgmp.sweep` has built each point's world once), then run on
/// `threads` threads with the GIL released. The reports as `hgmp.run` gives them, in the order
/// of `runs`.
#[pyfunction]
#[pyo3(signature = (config, runs, threads))]
pub fn run_many<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    runs: Vec<Vec<String>>,
    threads: usize,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let params = runs
        .iter()
        .map(|overrides| checked(config.as_deref(), overrides, &[]))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad_input)?;
    let texts = py
        .detach(|| in_parallel(&params, threads.max(1)))
        .map_err(bad_input)?;
    texts.iter().map(|t| pyjson::loads(py, t)).collect()
}

/// Every mission of `all` on up to `threads` threads, each taking the next one not yet taken.
fn in_parallel(all: &[Params], threads: usize) -> Result<Vec<String>, String> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<Result<String, String>>>> = Mutex::new(vec![None; all.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.min(all.len()) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(p) = all.get(k) else { break };
                    let r = run_one(p);
                    out.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(r);
                }
            });
        }
    });
    out.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("a mission of the sweep did not run".into())))
        .collect()
}

/// The number of threads the machine can run at once.
#[pyfunction]
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
