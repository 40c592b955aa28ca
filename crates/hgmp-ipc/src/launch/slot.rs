//! One agent's slot in the launcher's book and its `[restart]` rule's decisions: whether a
//! process that ended (or stopped answering) is started again, and at which tick. Sans-IO: the
//! slot knows what the launcher saw of the agent's current process; starting and killing
//! processes is the launcher's loop's.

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

/// The tick at which an agent lost in `tick`, restarted `restarts` times so far, is started
/// again: the next one after the rule's backoff, which doubles with every restart.
pub fn restart_tick(rule: &RestartRule, tick: u32, restarts: u32) -> u32 {
    let backoff = rule
        .backoff_ticks
        .saturating_mul(1u32.checked_shl(restarts).unwrap_or(u32::MAX));
    tick.saturating_add(1).saturating_add(backoff)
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

/// What the rule says of an agent the world lost.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AfterLoss {
    /// Its rule does not restart it.
    Stays,
    /// The rule would, but the agent has used its restarts.
    NoRestartLeft,
    /// It is started again at `tick`; a process that is still there is killed first, so that
    /// it cannot come back as a twin.
    RestartAt { tick: u32, kill_first: bool },
}

/// What the launcher knows of one agent it starts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AgentSlot {
    pub id: AgentId,
    /// Its process was SIGSTOPped and not continued.
    pub stopped: bool,
    pub restarts: u32,
    /// The tick at which it is to be started again, once lost.
    pub restart_at: Option<u32>,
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
            restart_at: None,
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

    /// The world lost it in `tick`, its process having ended with `exit` (none: still there).
    pub fn lost(&mut self, rule: &RestartRule, tick: u32, exit: Option<ExitStatus>) -> AfterLoss {
        if !wants_restart(rule.mode, exit) {
            return AfterLoss::Stays;
        }
        if self.restarts >= rule.max {
            return AfterLoss::NoRestartLeft;
        }
        let kill_first = exit.is_none();
        if kill_first {
            self.stopped = false;
        }
        let at = restart_tick(rule, tick, self.restarts);
        self.restart_at = Some(at);
        AfterLoss::RestartAt {
            tick: at,
            kill_first,
        }
    }

    /// Whether it is to be started again at `tick`; if so it counts as started.
    pub fn restart_due(&mut self, tick: u32) -> bool {
        if self.restart_at != Some(tick) {
            return false;
        }
        self.restart_at = None;
        self.restarts += 1;
        self.respawned();
        true
    }

    /// Lost, and not to be started again.
    pub fn gone(&self) -> bool {
        self.lost && self.restart_at.is_none()
    }
}
