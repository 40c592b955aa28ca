//! The tick scheduler over a [`transport::Transport`], the in-process transport, and the report
//! files. A mission here is a pure function of its parameters and seed; this crate does no IO
//! itself (callers write the files), starts no process and reads no clock.
#![forbid(unsafe_code)]

pub mod alloc;
pub mod host;
pub mod inproc;
pub mod mission;
pub mod output;
pub mod playbook;
pub mod stepping;
pub mod transport;

pub use mission::{
    EngineError, digest_line, run, run_inproc, run_inproc_faulted, run_inproc_faulted_in,
    run_inproc_in, run_inproc_observed, run_inproc_observed_in, run_inspected,
};
