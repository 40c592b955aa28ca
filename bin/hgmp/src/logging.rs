//! Logs: `RUST_LOG` filters (default `warn`), every line tagged with the process's role and id;
//! `--log-dir DIR` writes one file per process instead of standard error.

use crate::Failure;
use crate::outputs::{Outputs, check_outputs};
use std::path::Path;
use tracing_subscriber::EnvFilter;

/// Install the subscriber for a process named `who` (`world`, `hunter-0`, ...) and return the
/// span that tags its lines (keep it entered for the life of the process). A log folder that
/// cannot be made or written is bad input, named with its path (exit code 2).
pub fn init(who: &str, log_dir: Option<&Path>) -> Result<tracing::span::EnteredSpan, Failure> {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_target(false);
    match log_dir {
        Some(dir) => {
            check_outputs(&Outputs::default().dir("--log-dir", Some(dir)))?;
            let path = dir.join(format!("{who}.log"));
            let file = std::fs::File::create(&path).map_err(|e| {
                Failure::Input(format!(
                    "--log-dir {}: cannot create {}: {e}",
                    dir.display(),
                    path.display()
                ))
            })?;
            builder
                .with_ansi(false)
                .with_writer(std::sync::Mutex::new(file))
                .init();
        }
        None => builder.with_writer(std::io::stderr).init(),
    }
    Ok(tracing::info_span!("hgmp", process = who).entered())
}
