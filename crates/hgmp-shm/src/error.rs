//! What can go wrong with what a mission's processes share: its name, its files, its iceoryx2
//! services and ports.

use thiserror::Error;

/// Why a mission's shared resource could not be made, opened or used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ShmError {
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
    /// The mission file's config does not parse or check (boxed: the largest error by far,
    /// and rare).
    #[error("{0}")]
    Config(Box<hgmp_config::ConfigError>),
    #[error("{what}: {why}")]
    Io { what: String, why: std::io::Error },
    #[error(
        "mission {0} was not found: no world has created it (is `hgmp world --mission {0}` running?)"
    )]
    NoMission(String),
    #[error("mission {name} is already running{}: choose another --mission name, or stop it first", pid.map(|p| format!(" (its world is pid {p})")).unwrap_or_default())]
    MissionRunning { name: String, pid: Option<u32> },
    #[error(
        "the runtime folder {path:?} (HGMP_RUNTIME_DIR, or hgmp in the temp folder) cannot be \
         used: {why}"
    )]
    RuntimeDir {
        path: std::path::PathBuf,
        why: String,
    },
    #[error(
        "{path:?} is not a lock file, and it is in the way of mission {name}'s lock: move it away \
         or choose another --mission name"
    )]
    NotALock {
        name: String,
        path: std::path::PathBuf,
    },
    /// SIGINT or SIGTERM came while the process waited for the mission's services.
    #[error("interrupted by a signal while opening the mission's services")]
    Interrupted,
    #[error("{path}: not the mission's bells file ({why})")]
    Bells {
        path: std::path::PathBuf,
        why: String,
    },
    #[error(
        "{path}: not the mission's frontier field file (no magic number, another version, or too short)"
    )]
    Field { path: std::path::PathBuf },
    #[error("{path}: not a mission file: {why}")]
    BadMissionFile {
        path: std::path::PathBuf,
        why: serde_json::Error,
    },
}

impl From<hgmp_config::ConfigError> for ShmError {
    fn from(e: hgmp_config::ConfigError) -> Self {
        ShmError::Config(Box::new(e))
    }
}

impl ShmError {
    /// Wrap an iceoryx2 error with what was being done.
    pub fn iox(what: impl Into<String>, why: impl std::fmt::Debug) -> Self {
        ShmError::Iox {
            what: what.into(),
            why: format!("{why:?}"),
        }
    }

    pub fn io(what: impl Into<String>, why: std::io::Error) -> Self {
        ShmError::Io {
            what: what.into(),
            why,
        }
    }
}
