//! The bridge's log, as `hgmp`'s processes log (`bin/hgmp/src/logging.rs`): every line tagged
//! with the process's name; on standard error `RUST_LOG` filters, warnings by default and only
//! errors under `hgmp run` (`--launched`); `--log-dir DIR` writes `DIR/<name>.log` instead,
//! `info` by default.

use crate::Failure;
use std::io::IsTerminal;
use std::path::Path;
use tracing_subscriber::filter::Targets;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

fn filter(default: &str) -> (Targets, bool) {
    let fallback = || default.parse::<Targets>().expect("a valid default filter");
    match std::env::var("RUST_LOG") {
        Ok(s) if !s.trim().is_empty() => match s.parse::<Targets>() {
            Ok(f) => (f, true),
            Err(e) => {
                eprintln!("warning: RUST_LOG={s:?} ignored: {e}");
                (fallback(), false)
            }
        },
        _ => (fallback(), false),
    }
}

/// Install the subscriber for the process `who`; the span that tags its lines (keep it
/// entered). A log file that cannot be made is bad input, named with its path.
pub fn init(
    who: &str,
    log_dir: Option<&Path>,
    launched: bool,
) -> Result<tracing::span::EnteredSpan, Failure> {
    match log_dir {
        Some(dir) => {
            let path = dir.join(format!("{who}.log"));
            let file = std::fs::File::create(&path).map_err(|e| {
                Failure::Input(format!(
                    "--log-dir {}: cannot create {}: {e}",
                    dir.display(),
                    path.display()
                ))
            })?;
            tracing_subscriber::fmt()
                .with_target(false)
                .with_ansi(false)
                .with_writer(std::sync::Mutex::new(file))
                .finish()
                .with(filter("info").0)
                .init();
        }
        None => {
            let (filter, asked) = filter(if launched { "error" } else { "warn" });
            let colour = std::io::stderr().is_terminal()
                && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
            let builder = tracing_subscriber::fmt()
                .with_target(false)
                .with_ansi(colour)
                .with_writer(std::io::stderr);
            if asked {
                builder.finish().with(filter).init();
            } else {
                builder.without_time().finish().with(filter).init();
            }
        }
    }
    Ok(tracing::error_span!("hgmp", process = who).entered())
}
