//! Logs, every line tagged with the process's role and id (`hgmp{process=hunter-2}`): the
//! rules are hgmp-log's (shared with hgmp-bridge); this checks a `--log-dir` as the other
//! outputs are checked, so that a bad folder is bad input (exit code 2).

use crate::Failure;
use crate::outputs::{Outputs, check_outputs};
use std::path::Path;

/// Install the subscriber for a process named `who` (`world`, `hunter-0`, `launcher`, ...) and
/// return the span that tags its lines (keep it entered for the life of the process).
/// `launched`: started by `hgmp run` (standard error then shows only errors, unless `RUST_LOG`
/// says otherwise). A log folder that cannot be made or written is bad input, named with its
/// path (exit code 2).
pub fn init(
    who: &str,
    log_dir: Option<&Path>,
    launched: bool,
) -> Result<tracing::span::EnteredSpan, Failure> {
    if let Some(dir) = log_dir {
        check_outputs(&Outputs::default().dir("--log-dir", Some(dir)))?;
    }
    hgmp_log::init(who, log_dir, launched).map_err(|e| Failure::Input(e.to_string()))
}
