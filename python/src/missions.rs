//! Missions from Python: a config file and overrides read by the same hgmp-config functions as
//! `hgmp run`, checked as it checks them (so a bad input raises the message the CLI prints), and
//! run in-process with the GIL released, one or many on all cores.

use crate::allocator::{Failure, PyAllocator};
use crate::{bad_input, pyjson};
use hgmp_config::Mission;
use hgmp_engine::EngineError;
use hgmp_engine::alloc::{AllocError, Registry};
use hgmp_engine::stepping::Stepper;
use hgmp_model::fault_plan::FaultPlan;
use hgmp_model::params::Params;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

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
/// them, with the `--fault` lines (each checked against this mission), and the fault plan the
/// mission plays (the config's `[[faults]]` and `[restart]` and these), the same plan as
/// `hgmp run --transport inproc`'s; none when nothing is planned. What only a built world can
/// tell (enough free tiles) is checked when the mission's world is built, with the same message
/// ([`check_world`]).
pub fn checked_plan(
    path: Option<&Path>,
    overrides: &[String],
    faults: &[String],
) -> Result<(Params, Option<FaultPlan>), String> {
    let mission = parse(path, overrides)?;
    let specs = faults
        .iter()
        .map(|f| {
            hgmp_config::faults::parse_fault_for(f, &mission.params).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let team = mission.params.agents();
    let plan = hgmp_config::faults::plan(&mission, &specs, &team);
    Ok((mission.params.clone(), (!plan.is_empty()).then_some(plan)))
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

pub fn allocator_error(e: AllocError) -> String {
    format!("allocator: {e}")
}

/// One mission to its end, as `hgmp run --transport inproc` runs it (the task-state invariant
/// checked at every tick): the report as `--json` writes it. A world that cannot be built or
/// an allocator not known here says so in the words of [`check_world`] and [`check_allocator`].
fn run_one(params: &Params, plan: Option<FaultPlan>) -> Result<String, String> {
    let ran = match plan {
        Some(plan) => hgmp_engine::run_inproc_faulted(params, plan, |_| {}),
        None => hgmp_engine::run_inproc_observed(params, |_| {}),
    };
    let report = ran.map_err(|e| match e {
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

/// `hgmp.run`: the mission's report, the objects `json.loads` makes of `hgmp run --json`. With
/// `allocator` (its name and the Python object), the mission's gatherers decide by it.
#[pyfunction]
#[pyo3(signature = (config, overrides, faults, allocator=None))]
pub fn run<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    overrides: Vec<String>,
    faults: Vec<String>,
    allocator: Option<(String, Py<PyAny>)>,
) -> PyResult<Bound<'py, PyAny>> {
    let (params, plan) = checked_plan(config.as_deref(), &overrides, &faults).map_err(bad_input)?;
    let Some((name, object)) = allocator else {
        let text = py.detach(|| run_one(&params, plan)).map_err(bad_input)?;
        return pyjson::loads(py, &text);
    };
    let (registry, failure) = PyAllocator { name, object }
        .registry(py)
        .map_err(bad_input)?;
    check_world(&params).map_err(bad_input)?;
    registry
        .check(&params)
        .map_err(|e| bad_input(allocator_error(e)))?;
    let text = py.detach(|| run_python(&params, &registry, &failure, plan));
    if let Some(e) = failure.take(py) {
        return Err(e);
    }
    pyjson::loads(py, &text.map_err(bad_input)?)
}

/// [`run_one`] with a Python allocator: the same mission tick for tick (a stepped one, so that
/// it stops at the end of the tick in which the allocator failed), playing `plan` as
/// [`run_one`] does.
fn run_python(
    params: &Params,
    registry: &Registry,
    failure: &Failure,
    plan: Option<FaultPlan>,
) -> Result<String, String> {
    let mut stepper = Stepper::playing(params, registry, plan).map_err(|e| e.to_string())?;
    stepper.check_every_tick(true);
    while !stepper.finished() && !failure.failed() {
        stepper.advance(|_| {});
    }
    Ok(compact_json(params, &stepper.report()))
}

/// Check a mission (with its `--fault` lines) as `hgmp.run` would, without running it; its
/// allocator too unless `allocator` is false (a Python one will take its place).
#[pyfunction]
#[pyo3(signature = (config, overrides, faults=Vec::new(), allocator=true))]
pub fn check(
    config: Option<PathBuf>,
    overrides: Vec<String>,
    faults: Vec<String>,
    allocator: bool,
) -> PyResult<()> {
    let (params, _) = checked_plan(config.as_deref(), &overrides, &faults).map_err(bad_input)?;
    check_world(&params).map_err(bad_input)?;
    if allocator {
        check_allocator(&params).map_err(bad_input)?;
    }
    Ok(())
}

/// `hgmp.sweep`'s missions: one per entry of `runs` (its overrides, after the common ones),
/// each playing the `--fault` lines `faults` with its config's, all read before any runs
/// (`hgmp.sweep` has built each point's world once), then run on `threads` threads with the
/// GIL released. The reports as `hgmp.run` gives them, in the order of `runs`.
#[pyfunction]
#[pyo3(signature = (config, runs, threads, faults=Vec::new()))]
pub fn run_many<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    runs: Vec<Vec<String>>,
    threads: usize,
    faults: Vec<String>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let params = runs
        .iter()
        .map(|overrides| checked_plan(config.as_deref(), overrides, &faults))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad_input)?;
    let texts = py
        .detach(|| in_parallel(&params, threads.max(1)))
        .map_err(bad_input)?;
    texts.iter().map(|t| pyjson::loads(py, t)).collect()
}

/// Every mission of `all` (with its plan) on up to `threads` threads, each taking the next one
/// not yet taken.
fn in_parallel(all: &[(Params, Option<FaultPlan>)], threads: usize) -> Result<Vec<String>, String> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<Result<String, String>>>> = Mutex::new(vec![None; all.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.min(all.len()) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some((p, plan)) = all.get(k) else { break };
                    let r = run_one(p, plan.clone());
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
