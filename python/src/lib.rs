//! `hgmp._hgmp`, the extension module under the `hgmp` Python package (python/hgmp/): missions
//! and sweeps run in-process with the GIL released, recordings read into arrays, and the core
//! of the PettingZoo environment. Bad input raises `ValueError` with the message `hgmp` prints
//! (the same hgmp-config functions read it).

mod agent;
mod allocator;
mod env;
mod missions;
mod observe;
mod pyjson;
mod recording;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Bad input: a `ValueError` with the CLI's message.
fn bad_input(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

#[pymodule]
fn _hgmp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(missions::run, m)?)?;
    m.add_function(wrap_pyfunction!(missions::run_many, m)?)?;
    m.add_function(wrap_pyfunction!(missions::check, m)?)?;
    m.add_function(wrap_pyfunction!(missions::cores, m)?)?;
    m.add_function(wrap_pyfunction!(recording::read_recording, m)?)?;
    m.add_function(wrap_pyfunction!(agent::agent, m)?)?;
    m.add_class::<env::EnvCore>()?;
    m.add(
        "AllocatorError",
        m.py().get_type::<allocator::AllocatorError>(),
    )?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT", env::DEFAULT)?;
    m.add("STAY", env::STAY)?;
    m.add("UNKNOWN", observe::UNKNOWN)?;
    m.add("FREE", observe::FREE)?;
    m.add("BLOCKED", observe::BLOCKED)?;
    m.add("TASK", observe::TASK)?;
    m.add("DIRECTIONS", observe::DIRECTIONS.to_vec())?;
    Ok(())
}
