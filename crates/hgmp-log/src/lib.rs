//! Logs of HGMP's processes (`hgmp`'s world, agents and launcher, and `hgmp-bridge`), every line
//! tagged with the process's name (`hgmp{process=hunter-2}`).
//!
//! - On standard error: `RUST_LOG` filters (`LEVEL` and `TARGET=LEVEL` directives); without it,
//!   warnings (`warn`), or only errors for a process that `hgmp run` started (`launched`): the
//!   launcher says, once, what went wrong with the mission (a lost agent, an interruption), so
//!   its processes do not say it again. No timestamps unless `RUST_LOG` is set; colour only on a
//!   terminal, and never with `NO_COLOR` set (<https://no-color.org>).
//! - With a log folder, one file per process instead (`DIR/world.log`, `DIR/hunter-0.log`, ...),
//!   appended to: `RUST_LOG` filters, `info` by default (joins, faults, restarts, the end).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use tracing_subscriber::filter::Targets;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

/// A log file that cannot be opened, named with the folder the user gave and the file's path.
#[derive(Debug, thiserror::Error)]
#[error("--log-dir {}: cannot create {}: {source}", dir.display(), path.display())]
pub struct LogError {
    pub dir: PathBuf,
    pub path: PathBuf,
    pub source: std::io::Error,
}

/// Whether standard error gets ANSI colours: a terminal, and `NO_COLOR` unset or empty.
pub fn colour() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// The filter: `RUST_LOG` if set (and valid: `LEVEL` and `TARGET=LEVEL` directives, comma
/// separated, e.g. `info,hgmp_ipc::world=debug`), else `default`; and whether `RUST_LOG` gave
/// it. (Targets, not `EnvFilter`: the same directives without span and field filters, and
/// without the regex engine's build.)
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

/// `DIR/<who>.log`, opened for appending: a restarted agent's process writes after its
/// predecessor's lines, which say how that one ended.
pub fn open_log(dir: &Path, who: &str) -> Result<std::fs::File, LogError> {
    let path = dir.join(format!("{who}.log"));
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|source| LogError {
            dir: dir.to_path_buf(),
            path,
            source,
        })
}

/// Install the subscriber for a process named `who` (`world`, `hunter-0`, `launcher`,
/// `bridge-world`, ...) and return the span that tags its lines (keep it entered for the life of
/// the process). `launched`: started by `hgmp run` (standard error then shows only errors,
/// unless `RUST_LOG` says otherwise). A later call in the same process keeps the first one's
/// subscriber (a Python process may join missions one after another).
pub fn init(
    who: &str,
    log_dir: Option<&Path>,
    launched: bool,
) -> Result<tracing::span::EnteredSpan, LogError> {
    match log_dir {
        Some(dir) => {
            let file = open_log(dir, who)?;
            let (filter, _) = filter("info");
            tracing_subscriber::fmt()
                .with_target(false)
                .with_ansi(false)
                .with_writer(std::sync::Mutex::new(file))
                .finish()
                .with(filter)
                .try_init()
                .ok();
        }
        None => {
            let (filter, asked) = filter(if launched { "error" } else { "warn" });
            let builder = tracing_subscriber::fmt()
                .with_target(false)
                .with_ansi(colour())
                .with_writer(std::io::stderr);
            if asked {
                builder.finish().with(filter).try_init().ok();
            } else {
                builder.without_time().finish().with(filter).try_init().ok();
            }
        }
    }
    // At level ERROR, so that the tag is on every line whatever the filter lets through.
    Ok(tracing::error_span!("hgmp", process = who).entered())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_is_appended_to_and_a_missing_folder_is_named() {
        let dir = tempfile::tempdir().unwrap();
        use std::io::Write;
        writeln!(open_log(dir.path(), "hunter-0").unwrap(), "first").unwrap();
        writeln!(open_log(dir.path(), "hunter-0").unwrap(), "second").unwrap();
        let text = std::fs::read_to_string(dir.path().join("hunter-0.log")).unwrap();
        assert_eq!(text, "first\nsecond\n");
        let gone = dir.path().join("gone");
        let e = open_log(&gone, "world").unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("--log-dir {}: cannot create ", gone.display())),
            "{e}"
        );
        assert!(e.contains("world.log"), "{e}");
    }
}
