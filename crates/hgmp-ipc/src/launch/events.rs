//! What the launcher's loop and its book ([`super::book::Launcher`]) say to each other: the
//! events the loop saw ([`Event`]), how playing a fault went ([`Outcome`]), and the actions the
//! book asks for ([`Action`]).

use crate::supervise::{BlockKind, LauncherLine, Progress, WorldLine};
use hgmp_model::fault_plan::SelfPlayed;
use hgmp_model::messages::AgentId;
use std::process::ExitStatus;

/// An agent process that exited, as the loop saw it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exit {
    pub agent: AgentId,
    pub pid: u32,
    pub status: ExitStatus,
}

/// What the loop tells the book.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The world made its services: the agents may start.
    Ready,
    /// Every agent joined; the mission runs.
    Started,
    /// (Supervised) tick T is about to begin; the world waits for `go`.
    Tick(u32),
    /// The world gave up on `agent`; `exit` is how the agent's current process ended, as the
    /// loop sees it now (none: still there).
    Lost {
        agent: AgentId,
        tick: u32,
        how: String,
        exit: Option<ExitStatus>,
    },
    Rejoined {
        agent: AgentId,
        tick: u32,
        recovered: u32,
    },
    Progress(Progress),
    /// A block of the world's: a report, the digests or the timings.
    Block(BlockKind, String),
    /// Nothing came from the world for a while.
    Timer,
    /// The answer to [`Action::Look`]: the processes seen exited since the last look, in slot
    /// order.
    Looked(Vec<Exit>),
    /// The answer to [`Action::Play`].
    Played(Outcome),
}

impl Event {
    /// The event a line of the world's is; a loss comes with what `exit_of` sees of the
    /// agent's current process. None for a block's line (the reader sends `Block` with its
    /// bytes).
    pub fn heard(
        line: WorldLine,
        exit_of: impl FnOnce(AgentId) -> Option<ExitStatus>,
    ) -> Option<Event> {
        Some(match line {
            WorldLine::Ready => Event::Ready,
            WorldLine::Started => Event::Started,
            WorldLine::Tick(t) => Event::Tick(t),
            WorldLine::Lost { agent, tick, how } => Event::Lost {
                agent,
                tick,
                how,
                exit: exit_of(agent),
            },
            WorldLine::Rejoined {
                agent,
                tick,
                recovered,
            } => Event::Rejoined {
                agent,
                tick,
                recovered,
            },
            WorldLine::Progress(p) => Event::Progress(p),
            WorldLine::Block { .. } => return None,
        })
    }
}

/// How playing a fault on a process went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The process was not running: nothing was sent.
    NotRunning,
    /// It was running, and the signal (if any) was sent.
    Done,
    /// Sending the signal failed.
    Failed(String),
}

/// A signal the launcher sends for a fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// SIGKILL, and the process reaped (so that the world sees a dead node at once).
    Kill,
    /// SIGSTOP, and a wait until the kernel shows the process stopped.
    Stop,
    /// SIGCONT.
    Continue,
}

/// What the book asks the loop to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Start `agent`'s process for tick `from`; it plays `plays` itself (the plan's crashes
    /// and absences).
    Spawn {
        agent: AgentId,
        from: u32,
        plays: SelfPlayed,
    },
    /// Send a fault's signal to `agent`'s process, if it runs. Answer `Played`.
    Play {
        agent: AgentId,
        signal: Option<Signal>,
    },
    /// SIGKILL `agent`'s process, if it is still there, and reap it.
    Kill(AgentId),
    /// Look at every agent process; answer `Looked`.
    Look,
    Tell(LauncherLine),
    /// Hand a progress line to the caller.
    Progress(Progress),
    /// A timings mark.
    Mark(&'static str),
}
