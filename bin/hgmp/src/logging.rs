//! Logs, every line tagged with the process's role and id (`hgmp{process=hunter-2}`).
//!
//! - On standard error: `RUST_LOG` filters (`LEVEL` and `TARGET=LEVEL` directives); without it, warnings (`warn`), or only errors for a
//!   process that `hgmp run` started (`--launched`): the launcher says, once, what went wrong
//!   with the mission (a lost agent, an interruption), so its processes do not say it again.
//!   No timestamps unless `RUST_LOG` is set; colour only on a terminal, and never with
//!   `NO_COLOR` set (<https://no-color.org>).
//! - `--log-dir DIR` writes one file per process instead (`DIR/world.log`, `DIR/hunter-0.log`,
//!   ...): `RUST_LOG` filters, `info` by default (joins, faults, restarts, the mission's end).

use crate::Failure;
use crate::outputs::{Outputs, check_outputs};
use std::io::IsTerminal;
use std::path::Path;
use tracing_subscriber::filter::Targets;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

/// Whether standard error gets ANSI colours: a terminal, and `NO_COLOR` unset or empty.
pub fn colour() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// The filter: `RUST_LOG` if set (and valid: `LEVEL` and `TARGET=LEVEL` directives, comma
/// separated, e.g. `info,hgmp_ipc::world=debug`), else `default`. (Targets, not `EnvFilter`:
/// the same directives without span and field filters, and without the regex engine's build.)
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
    match log_dir {
        Some(dir) => {
            check_outputs(&Outputs::default().dir("--log-dir", Some(dir)))?;
            let path = dir.join(format!("{who}.log"));
            // Appended to: a restarted agent's process writes after its predecessor's lines,
            // which say how that one ended.
            let file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&path)
                .map_err(|e| {
                    Failure::Input(format!(
                        "--log-dir {}: cannot create {}: {e}",
                        dir.display(),
                        path.display()
                    ))
                })?;
            let (filter, _) = filter("info");
            tracing_subscriber::fmt()
                .with_target(false)
                .with_ansi(false)
                .with_writer(std::sync::Mutex::new(file))
                .finish()
                .with(filter)
                .init();
        }
        None => {
            let (filter, asked) = filter(if launched { "error" } else { "warn" });
            let builder = tracing_subscriber::fmt()
                .with_target(false)
                .with_ansi(colour())
                .with_writer(std::io::stderr);
            if asked {
                builder.finish().with(filter).init();
            } else {
                builder.without_time().finish().with(filter).init();
            }
        }
    }
    // At level ERROR, so that the tag is on every line whatever the filter lets through.
    Ok(tracing::error_span!("hgmp", process = who).entered())
}
