//! Errors of the multi-process runtime, and why a mission was stopped from outside.

use hgmp_model::messages::AgentId;
use thiserror::Error;

/// What went wrong in a world, agent or launcher process.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum IpcError {
    /// A message this process was to send does not fit its wire type.
    #[error("cannot send: {0}")]
    Encode(#[from] hgmp_proto::convert::ProtoError),
    /// An iceoryx2 call failed; `what` says which, `why` is iceoryx2's error.
    #[error("iceoryx2: {what}: {why}")]
    Iox { what: String, why: String },
    /// The mission's name, files or shared resources (`hgmp_shm`).
    #[error(transparent)]
    Shm(#[from] hgmp_shm::ShmError),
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
    #[error("a mission of {agents} agent processes does not fit on this machine: {why}")]
    TooLarge { agents: u64, why: String },
    /// The mission was ended from outside: by a signal, by its launcher, or because its
    /// launcher is gone (the text of a [`Stop`], or the launcher's account of one).
    #[error("{0}")]
    Stopped(String),
    #[error("{agent} is not an agent of mission {mission}")]
    NotAnAgent { agent: AgentId, mission: String },
    #[error("no gatherer {0}")]
    NoGatherer(u32),
    /// The mission's parameters build no world (map, team).
    #[error("{0}")]
    World(#[from] hgmp_model::world::WorldError),
    /// The tick loop failed (not stopped from outside).
    #[error("{0}")]
    Engine(#[from] hgmp_engine::EngineError),
    #[error("{0}")]
    Transport(#[from] hgmp_engine::transport::TransportError),
    #[error("unknown restart policy {0:?}")]
    RestartPolicy(String),
    #[error("the world process of mission {name} failed ({status}) and left no report")]
    WorldFailed {
        name: String,
        status: std::process::ExitStatus,
    },
    /// The world process exited with code 2 before it had the mission: bad input, or the name
    /// in use (it said which on its standard error).
    #[error("the world process of mission {name} refused to start ({status})")]
    WorldRefused {
        name: String,
        status: std::process::ExitStatus,
    },
    /// A second process for an agent whose slot another process has.
    #[error(
        "mission {mission} has {agent} running in another process already{}: a second one is \
         refused",
        pid.map(|p| format!(" (pid {p})")).unwrap_or_default()
    )]
    SlotTaken {
        agent: AgentId,
        mission: String,
        pid: Option<u32>,
    },
    #[error("reading the world's report: {0}")]
    WorldReport(serde_json::Error),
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

/// Why a world ends its mission before the last tick, from outside the model.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum Stop {
    /// SIGINT or SIGTERM.
    #[error("interrupted by a signal")]
    Signal,
    /// The launcher's input closed or failed.
    #[error("the launcher is gone ({0})")]
    LauncherGone(String),
    /// The launcher said `stop REASON`.
    #[error("stopped by the launcher: {0}")]
    ByLauncher(String),
    #[error("unexpected line from the launcher: {0:?}")]
    BadLine(String),
    #[error("the launcher answered go {go} to tick {tick}")]
    WrongGo { go: u32, tick: u32 },
    /// Every agent was lost and none came back; the last loss, if any.
    #[error("every agent was lost{} and none joined again", last.map(|(a, t)| format!(" (the last, {a}, in tick {t})")).unwrap_or_default())]
    AllLost { last: Option<(AgentId, u32)> },
}
