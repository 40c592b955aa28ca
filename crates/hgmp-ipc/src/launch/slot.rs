//! One agent's slot in the launcher's book, and its `[restart]` rule's decisions the fault plan
//! does not make: whether a process that ended before the mission started is started again,
//! and whether a process's end counts as a failure. Sans-IO: the slot knows what the launcher
//! saw of the agent's current process; starting and killing processes is the launcher's loop's.

use hgmp_config::faults::{RestartMode, RestartRule};
use hgmp_model::messages::AgentId;
use std::process::ExitStatus;

/// Whether `mode` restarts an agent whose process ended with `exit` (none: it is still there,
/// stopped or silent, and counts as failed).
pub fn wants_restart(mode: RestartMode, exit: Option<ExitStatus>) -> bool {
    match (mode, exit) {
        (RestartMode::Never, _) => false,
        (RestartMode::OnFailure, Some(status)) => !status.success(),
        (RestartMode::OnFailure, None) | (RestartMode::Always, _) => true,
    }
}

/// What the rule says of a process that died before the mission started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EarlyDeath {
    /// Start it again, now.
    Restart,
    /// The rule would, but the agent has used its restarts.
    NoRestartLeft,
    /// The rule does not restart it.
    NotCovered,
}

/// What the launcher knows of one agent it starts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AgentSlot {
    pub id: AgentId,
    /// Its process was SIGSTOPped and not continued.
    pub stopped: bool,
    /// Restarts before the mission started.
    pub restarts: u32,
    /// Its current process joined the mission (before the start, or as a rejoin).
    pub joined: bool,
    /// The world lost it and has not taken it in again.
    pub lost: bool,
}

impl AgentSlot {
    pub fn new(id: AgentId) -> Self {
        AgentSlot {
            id,
            stopped: false,
            restarts: 0,
            joined: false,
            lost: false,
        }
    }

    /// A new process is started for it (the old one is dead).
    fn respawned(&mut self) {
        self.stopped = false;
        self.joined = false;
    }

    /// Its process ended with `status` before the mission started; on `Restart` it counts as
    /// started again.
    pub fn died_early(&mut self, rule: &RestartRule, status: ExitStatus) -> EarlyDeath {
        if !wants_restart(rule.mode, Some(status)) {
            return EarlyDeath::NotCovered;
        }
        if self.restarts >= rule.max {
            return EarlyDeath::NoRestartLeft;
        }
        self.restarts += 1;
        self.respawned();
        EarlyDeath::Restart
    }
}
