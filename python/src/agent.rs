//! `python -m hgmp.agent`: this Python process as one agent process of a multi-process mission,
//! the Rust agent runtime (`hgmp_ipc::agent`, what `hgmp gatherer` runs) speaking the protocol,
//! and a gatherer's decisions those of a Python allocator in place of the mission's own
//! gatherer-side allocator. The runtime runs with the GIL released; the allocator takes it for
//! each call. A failure of the allocator makes the process leave the mission, as SIGTERM does.
//! Its log is an `hgmp` agent's (hgmp-log: warnings on standard error, or `--log-dir`).

use crate::allocator::{Failure, PyAllocator};
use crate::bad_input;
use hgmp_engine::alloc::Registry;
use hgmp_ipc::IpcError;
use hgmp_ipc::agent::{AgentProcess, Exit};
use hgmp_model::messages::{AgentId, Role};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::time::Duration;

/// Join mission `mission` as agent `id` of `role` (`hunter`, `gatherer`, `generalist`) and take
/// part until it ends: `"finished"`, or `"terminated"` (SIGINT, SIGTERM). With `allocator` (a
/// gatherer only), its name and object decide for the gatherer. A join the world refuses (the
/// agent runs in another process already) raises ValueError, as `hgmp gatherer` exits 2; what
/// else keeps the process from joining or taking part raises RuntimeError naming the agent, the
/// world ending the mission early too; a failure of the allocator raises its `AllocatorError`.
/// The process's log: as `hgmp gatherer --log-dir`'s (`log_dir/gatherer-1.log`), or warnings on
/// standard error (`RUST_LOG` filters both); the first call in a process sets it up.
#[pyfunction]
#[pyo3(signature = (role, mission, id, join_timeout_ms, allocator=None, log_dir=None))]
pub fn agent(
    py: Python<'_>,
    role: &str,
    mission: String,
    id: u32,
    join_timeout_ms: u64,
    allocator: Option<(String, Py<PyAny>)>,
    log_dir: Option<PathBuf>,
) -> PyResult<&'static str> {
    let role = match role {
        "hunter" => Role::Hunter,
        "gatherer" => Role::Gatherer,
        "generalist" => Role::Generalist,
        other => {
            return Err(bad_input(format!(
                "{other:?} is not a role: hunter, gatherer or generalist"
            )));
        }
    };
    let me = AgentId { role, index: id };
    let who = format!("{}-{id}", role.name());
    let _log =
        hgmp_log::init(&who, log_dir.as_deref(), false).map_err(|e| bad_input(e.to_string()))?;
    let failure = Failure::leaving();
    let registry = match allocator {
        Some(_) if role != Role::Gatherer => {
            return Err(bad_input(format!(
                "{me}: --allocator is a gatherer's: a {} decides by the mission's scheme",
                role.name()
            )));
        }
        Some((name, object)) => {
            Registry::built_in().instead(PyAllocator { name, object }.maker(py, &failure))
        }
        None => Registry::built_in(),
    };
    let timeout = Duration::from_millis(join_timeout_ms);
    let ran = py.detach(|| {
        AgentProcess::join_with(&mission, me, timeout, &registry).and_then(AgentProcess::run)
    });
    if let Some(e) = failure.take(py) {
        return Err(e);
    }
    match ran {
        Ok(Exit::Finished) => Ok("finished"),
        Ok(Exit::Terminated) => Ok("terminated"),
        Ok(Exit::Aborted) => Err(PyRuntimeError::new_err(format!(
            "{me}: the world ended the mission early: leaving"
        ))),
        Err(e @ IpcError::SlotTaken { .. }) => Err(bad_input(format!("{me}: {e}"))),
        Err(e) => Err(PyRuntimeError::new_err(format!("{me}: {e}"))),
    }
}
