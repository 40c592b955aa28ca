//! Errors of the multi-process runtime.

use thiserror::Error;

/// What went wrong in a world, agent or launcher process.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum IpcError {
    /// An iceoryx2 call failed; `what` says which, `why` is iceoryx2's error.
    #[error("iceoryx2: {what}: {why}")]
    Iox { what: String, why: String },
    #[error(
        "mission name {0:?} is not valid: use 1 to 64 characters of A-Z a-z 0-9 _ -, the first a \
         letter or digit"
    )]
    MissionName(String),
    #[error(
        "the mission's runtime directory {dir:?} is {over} bytes too long for iceoryx2's sockets \
         (at most 107 bytes with the file names inside): choose a shorter --mission name or \
         HGMP_RUNTIME_DIR"
    )]
    PathTooLong {
        dir: std::path::PathBuf,
        over: usize,
    },
    #[error("{0}")]
    Config(#[from] hgmp_config::ConfigError),
    #[error("{what}: {why}")]
    Io { what: String, why: std::io::Error },
    #[error("no agent joined for {timeout_ms} ms (runtime.join_timeout_ms); missing: {missing}")]
    JoinTimeout { timeout_ms: u64, missing: String },
    #[error("the world of mission {0} is gone (its process died): leaving")]
    WorldGone(String),
    #[error("the world ended the mission: {0}")]
    Aborted(String),
    #[error(
        "mission {0} was not found: no world has created it (is `hgmp world --mission {0}` running?)"
    )]
    NoMission(String),
    #[error("mission {name} is already running{}: choose another --mission name, or stop it first", pid.map(|p| format!(" (its world is pid {p})")).unwrap_or_default())]
    MissionRunning { name: String, pid: Option<u32> },
    #[error("a mission of {agents} agent processes does not fit on this machine: {why}")]
    TooLarge { agents: u64, why: String },
    /// The mission was ended from outside: by a signal, by its launcher, or because its
    /// launcher is gone.
    #[error("{0}")]
    Stopped(String),
    #[error("{0}")]
    Other(String),
}

impl IpcError {
    /// Wrap an iceoryx2 error with what was being done.
    pub fn iox(what: impl Into<String>, why: impl std::fmt::Debug) -> Self {
        IpcError::Iox {
            what: what.into(),
            why: format!("{why:?}"),
        }
    }

    pub fn io(what: impl Into<String>, why: std::io::Error) -> Self {
        IpcError::Io {
            what: what.into(),
            why,
        }
    }
}
