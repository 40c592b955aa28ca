//! Logs: `RUST_LOG` filters (default `warn`), every line tagged with the process's role and id;
//! `--log-dir DIR` writes one file per process instead of standard error.

use std::path::Path;
use tracing_subscriber::EnvFilter;

/// Install the subscriber for a process named `who` (`world`, `hunter-0`, ...) and return the
/// span that tags its lines (keep it entered for the life of the process).
pub fn init(who: &str, log_dir: Option<&Path>) -> anyhow::Result<tracing::span::EnteredSpan> {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_target(false);
    match log_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir)?;
            let file = std::fs::File::create(dir.join(format!("{who}.log")))?;
            builder
                .with_ansi(false)
                .with_writer(std::sync::Mutex::new(file))
                .init();
        }
        None => builder.with_writer(std::io::stderr).init(),
    }
    Ok(tracing::info_span!("hgmp", process = who).entered())
}
