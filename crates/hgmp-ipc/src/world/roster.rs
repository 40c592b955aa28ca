//! The world's book of its agents' slots, sans-IO: which process and node each slot is bound
//! to, who is expected at a barrier, who missed deadlines and was lost, who asked to come back
//! and was taken in again, and what each slot's processes said they refused or got no answer
//! to. No iceoryx2 and no clock in here: the world's loop (`world/mod.rs`, `barrier.rs`) reads
//! the ports and the kernel and tells the roster what it saw; nodes are iceoryx2's node ids as
//! numbers (`UniqueNodeId::value`), and whether a process lives is asked through a closure.

use crate::supervise;
use hgmp_model::messages::{AgentId, Role};
use hgmp_shm::ProcId;
use tracing::{debug, info, warn};

/// Deadlines missed in a row after which the world stops waiting for an agent.
pub(crate) const LOST_AFTER: u32 = 3;

/// An agent the world gave up on, when and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loss {
    pub agent: AgentId,
    pub tick: u32,
    pub why: &'static str,
    /// `supervise::DEAD_NODE`, `supervise::EXITED`, `supervise::DEADLINE`, or `PLANNED`.
    pub how: &'static str,
}

/// The `how` of a loss the fault plan made (no degradation: the plan said so).
pub const PLANNED: &str = "plan";

impl Loss {
    pub fn planned(&self) -> bool {
        self.how == PLANNED
    }
}

/// A phase an agent did not finish in time.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Miss {
    pub agent: AgentId,
    pub tick: u32,
    pub phase: &'static str,
}

/// What the world knows of one slot.
#[derive(Clone, Debug, Default)]
struct Slot {
    /// The node the slot joined from: later messages must come from it.
    node: Option<u128>,
    /// The pid its JOIN gave (0: not joined).
    pid: u32,
    /// That process, where it runs on this host (checked for death).
    proc: Option<ProcId>,
    /// Deadlines missed in a row.
    missed_in_a_row: u32,
    /// Given up on: no longer waited for (until it joins again).
    lost: bool,
    /// Absent by a planned fault: not waited for, and no loss, until it is back.
    absent: bool,
    /// Its loss was handed to the model already.
    reported_lost: bool,
    /// What the slot's current process last said of its unanswered requests.
    unanswered_last: u32,
    /// What the current process said it refused so far, and what its predecessors refused.
    refused: u32,
    refused_before: u32,
}

/// Every slot of the mission, in slot order, and the world's records of them.
#[derive(Clone, Debug)]
pub struct Roster {
    agents: Vec<AgentId>,
    slots: Vec<Slot>,
    /// JOINs that came while the world waited for something else: (slot, node, pid).
    pending_joins: Vec<(usize, u128, u32)>,
    /// Slots taken in again at the start of this tick, and whether the launcher restarted
    /// them (else they came back by themselves).
    rejoined_now: Vec<(usize, bool)>,
    /// Agents whose process the launcher saw exit before they joined (again).
    died_unjoined: Vec<AgentId>,
    /// Agents that missed a phase deadline, in order.
    pub misses: Vec<Miss>,
    /// Every loss, in order.
    pub losses: Vec<Loss>,
    /// Requests each agent said got no answer from a gatherer in time: (agent, count), in the
    /// order they were first reported.
    pub(crate) unanswered: Vec<(AgentId, u32)>,
}

impl Roster {
    /// The slots of `agents` (in sender order, which is `AgentId`'s order), none joined.
    pub(crate) fn new(agents: Vec<AgentId>) -> Self {
        Roster {
            slots: vec![Slot::default(); agents.len()],
            agents,
            pending_joins: Vec::new(),
            rejoined_now: Vec::new(),
            died_unjoined: Vec::new(),
            misses: Vec::new(),
            losses: Vec::new(),
            unanswered: Vec::new(),
        }
    }

    pub(crate) fn agents(&self) -> &[AgentId] {
        &self.agents
    }

    pub(crate) fn len(&self) -> usize {
        self.agents.len()
    }

    pub fn agent(&self, slot: usize) -> AgentId {
        self.agents[slot]
    }

    /// The slot of an agent of the mission.
    pub(crate) fn slot_of(&self, id: AgentId) -> Option<usize> {
        self.agents.binary_search(&id).ok()
    }

    /// The slot a JOIN names, if sender, role and index are those of one agent.
    pub(crate) fn join_slot(&self, sender: u32, role: Option<Role>, index: u32) -> Option<usize> {
        let slot = sender as usize;
        let fits = slot < self.len()
            && role == Some(self.agents[slot].role)
            && index == self.agents[slot].index;
        fits.then_some(slot)
    }

    // ---- binding slots to processes ----------------------------------------------------------

    /// The node `slot` joined from.
    pub(crate) fn node(&self, slot: usize) -> Option<u128> {
        self.slots.get(slot).and_then(|s| s.node)
    }

    /// Whether a message from `node` may speak for `slot`.
    // "From the node it joined from", not a conversion.
    #[allow(clippy::wrong_self_convention)]
    pub(crate) fn from_joined(&self, slot: usize, node: u128) -> bool {
        self.node(slot) == Some(node)
    }

    /// The slot bound to `node`.
    pub(crate) fn slot_of_node(&self, node: u128) -> Option<usize> {
        self.slots.iter().position(|s| s.node == Some(node))
    }

    /// `n` of `agent`'s unanswered requests were to a gatherer the fault plan ended during
    /// the tick: no degradation, the plan said so.
    pub(crate) fn excuse_unanswered(&mut self, agent: AgentId, n: u32) {
        if let Some(i) = self.unanswered.iter().position(|(a, _)| *a == agent) {
            self.unanswered[i].1 = self.unanswered[i].1.saturating_sub(n);
            if self.unanswered[i].1 == 0 {
                self.unanswered.remove(i);
            }
        }
    }

    /// The process `slot` joined from, where it runs on this host.
    pub(crate) fn proc_of(&self, slot: usize) -> Option<ProcId> {
        self.slots.get(slot).and_then(|s| s.proc)
    }

    /// The process ids the agents joined with, in slot order (0: not joined).
    #[cfg(test)]
    pub(crate) fn pids(&self) -> Vec<u32> {
        self.slots.iter().map(|s| s.pid).collect()
    }

    /// The process ids to watch for an exit, in slot order: joined and not lost (0: none).
    pub(crate) fn watched_pids(&self) -> Vec<u32> {
        let watched = |s: &Slot| {
            if s.node.is_some() && !s.lost {
                s.pid
            } else {
                0
            }
        };
        self.slots.iter().map(watched).collect()
    }

    pub(crate) fn all_joined(&self) -> bool {
        self.slots.iter().all(|s| s.node.is_some())
    }

    /// The agents that have not joined.
    pub(crate) fn missing(&self) -> Vec<AgentId> {
        let unbound = |(a, s): (&AgentId, &Slot)| s.node.is_none().then_some(*a);
        self.agents
            .iter()
            .zip(&self.slots)
            .filter_map(unbound)
            .collect()
    }

    /// First join wins: a JOIN for `slot` from `node` is taken if the slot is free or bound to
    /// that node, or if the process bound to it is dead (`alive` says).
    pub(crate) fn may_join(
        &self,
        slot: usize,
        node: u128,
        alive: impl Fn(&ProcId) -> bool,
    ) -> bool {
        let s = &self.slots[slot];
        s.node.is_none_or(|j| j == node) || s.proc.is_some_and(|p| !alive(&p))
    }

    /// Bind `slot` to the process that sent its JOIN (`proc`: that pid as the kernel has it
    /// now); false if that process is gone already.
    pub(crate) fn bind(&mut self, slot: usize, node: u128, pid: u32, proc: Option<ProcId>) -> bool {
        if pid != 0 && proc.is_none() {
            return false;
        }
        let s = &mut self.slots[slot];
        s.node = Some(node);
        s.pid = pid;
        s.proc = proc;
        true
    }

    /// Forget the process `slot` joined from (it died before the mission started): the slot
    /// waits for a new process. True if it was bound.
    pub(crate) fn unbind(&mut self, slot: usize) -> bool {
        let s = &mut self.slots[slot];
        let was = s.node.is_some();
        s.node = None;
        s.pid = 0;
        s.proc = None;
        was
    }

    /// Joined slots whose process `alive` says is dead.
    pub(crate) fn exited(&self, alive: impl Fn(&ProcId) -> bool) -> Vec<usize> {
        let dead = |s: &Slot| s.node.is_some() && s.proc.is_some_and(|p| !alive(&p));
        (0..self.len()).filter(|&i| dead(&self.slots[i])).collect()
    }

    /// The launcher saw process `pid` of `agent` exit: the slot, if that is the process it is
    /// bound to; a death of a process that had not joined is kept for [`Self::died_unjoined`].
    pub(crate) fn launcher_saw_exit(&mut self, agent: AgentId, pid: u32) -> Option<usize> {
        match self.slot_of(agent) {
            Some(slot) if self.slots[slot].node.is_some() && self.slots[slot].pid == pid => {
                Some(slot)
            }
            Some(_) => {
                self.died_unjoined.push(agent);
                None
            }
            None => None,
        }
    }

    /// Agents whose process exited before they joined (again).
    pub(crate) fn died_unjoined(&self) -> &[AgentId] {
        &self.died_unjoined
    }

    /// Forget the deaths of processes that had not joined, of the agents `forget` selects.
    pub(crate) fn forget_unjoined(&mut self, forget: impl Fn(&AgentId) -> bool) {
        self.died_unjoined.retain(|a| !forget(a));
    }

    // ---- deadlines and losses ----------------------------------------------------------------

    pub(crate) fn is_lost(&self, slot: usize) -> bool {
        self.slots[slot].lost
    }

    /// Who a barrier waits for: the slots `role_wanted` selects that are neither lost nor
    /// absent.
    pub(crate) fn expected(&self, role_wanted: impl Fn(AgentId) -> bool) -> Vec<bool> {
        let want = |(a, s): (&AgentId, &Slot)| role_wanted(*a) && !s.lost && !s.absent;
        self.agents.iter().zip(&self.slots).map(want).collect()
    }

    pub(crate) fn is_absent(&self, slot: usize) -> bool {
        self.slots[slot].absent
    }

    /// The fault plan makes `slot` absent (or back): it is not waited for meanwhile.
    pub(crate) fn set_absent(&mut self, slot: usize, absent: bool) {
        let s = &mut self.slots[slot];
        s.absent = absent && !s.lost;
        s.missed_in_a_row = 0;
    }

    /// The fault plan loses `slot` in `tick`: the model has it from the plan, so it is not
    /// among [`Self::take_lost`]; false if it was lost already.
    pub(crate) fn lose_planned(&mut self, slot: usize, tick: u32) -> bool {
        let s = &mut self.slots[slot];
        if s.lost {
            return false;
        }
        s.lost = true;
        s.absent = false;
        s.reported_lost = true;
        self.losses.push(Loss {
            agent: self.agents[slot],
            tick,
            why: "a fault of the plan",
            how: PLANNED,
        });
        true
    }

    /// `slot` answered in time.
    pub(crate) fn answered(&mut self, slot: usize) {
        self.slots[slot].missed_in_a_row = 0;
    }

    /// `slot` missed the deadline of `phase`; true if that was its [`LOST_AFTER`]th in a row
    /// and it is lost now.
    pub(crate) fn miss(&mut self, slot: usize, tick: u32, phase: &'static str) -> bool {
        let agent = self.agents[slot];
        self.misses.push(Miss { agent, tick, phase });
        let s = &mut self.slots[slot];
        s.missed_in_a_row += 1;
        if s.missed_in_a_row < LOST_AFTER {
            return false;
        }
        s.lost = true;
        s.absent = false;
        self.losses.push(Loss {
            agent,
            tick,
            why: "no reply in 3 phases in a row",
            how: supervise::DEADLINE,
        });
        true
    }

    /// Give up on `slot` (its process is dead: `how` says how the world knows); false if it
    /// was lost already.
    pub(crate) fn lose(&mut self, slot: usize, tick: u32, how: &'static str) -> bool {
        if self.slots[slot].lost {
            return false;
        }
        let agent = self.agents[slot];
        let why = if how == supervise::DEAD_NODE {
            "its process died (iceoryx2 dead-node detection)"
        } else {
            "its process exited"
        };
        warn!(%agent, "{why}: the mission goes on without it");
        self.slots[slot].lost = true;
        self.slots[slot].absent = false;
        self.losses.push(Loss {
            agent,
            tick,
            why,
            how,
        });
        true
    }

    /// The agents lost since the last call (for the model), in slot order.
    pub(crate) fn take_lost(&mut self) -> Vec<AgentId> {
        let mut out = Vec::new();
        for (slot, s) in self.slots.iter_mut().enumerate() {
            if s.lost && !s.reported_lost {
                s.reported_lost = true;
                out.push(self.agents[slot]);
            }
        }
        out
    }

    /// The last loss of `agent`.
    pub(crate) fn last_loss_of(&self, agent: AgentId) -> Option<&Loss> {
        self.losses.iter().rev().find(|l| l.agent == agent)
    }

    /// The agents the world stopped waiting for.
    #[cfg(test)]
    pub(crate) fn lost_agents(&self) -> Vec<AgentId> {
        let lost = |(a, s): (&AgentId, &Slot)| s.lost.then_some(*a);
        self.agents
            .iter()
            .zip(&self.slots)
            .filter_map(lost)
            .collect()
    }

    /// Every slot is lost and none asked to come back.
    pub(crate) fn all_lost(&self) -> bool {
        self.slots.iter().all(|s| s.lost) && self.pending_joins.is_empty()
    }

    // ---- coming back -------------------------------------------------------------------------

    /// A JOIN that came during a phase (`slot`: the one it names, if any): kept for the start
    /// of the next tick if that slot is lost and the model knows it; false if refused.
    pub(crate) fn stash_join(&mut self, slot: Option<usize>, node: u128, pid: u32) -> bool {
        if let Some(slot) = slot {
            let agent = self.agents[slot];
            self.died_unjoined.retain(|a| *a != agent);
        }
        match slot {
            Some(slot) if self.slots[slot].lost && self.slots[slot].reported_lost => {
                self.pending_joins.push((slot, node, pid));
                true
            }
            _ => false,
        }
    }

    /// Take the stashed JOINs of lost slots in (`proc_of`: a pid as the kernel has it now):
    /// those slots take part again from this tick. The agents taken in.
    pub(crate) fn admit(
        &mut self,
        tick: u32,
        proc_of: impl Fn(u32) -> Option<ProcId>,
    ) -> Vec<AgentId> {
        let mut out = Vec::new();
        for (slot, node, pid) in std::mem::take(&mut self.pending_joins) {
            if !self.slots[slot].lost {
                continue;
            }
            let agent = self.agents[slot];
            if !self.bind(slot, node, pid, proc_of(pid)) {
                debug!(%agent, "a join from a process that is gone");
                continue;
            }
            info!(%agent, pid, tick, "rejoined");
            let s = &mut self.slots[slot];
            s.lost = false;
            s.absent = false;
            s.reported_lost = false;
            s.missed_in_a_row = 0;
            s.refused_before += std::mem::take(&mut s.refused);
            s.unanswered_last = 0;
            self.rejoined_now.push((slot, false));
            out.push(agent);
        }
        out
    }

    /// Of the slots taken in this tick, those the launcher restarted (it named them in `go`).
    pub(crate) fn mark_restarted(&mut self, restarted: &[AgentId]) {
        for (slot, r) in &mut self.rejoined_now {
            *r = restarted.contains(&self.agents[*slot]);
        }
    }

    /// The slots taken in this tick (and whether restarted), once.
    pub(crate) fn take_rejoined(&mut self) -> Vec<(usize, bool)> {
        std::mem::take(&mut self.rejoined_now)
    }

    // ---- what agents say of themselves ---------------------------------------------------------

    /// What `slot`'s process said with its step: its running counts of refused messages and of
    /// requests that got no answer. How many more went unanswered since it last said.
    pub(crate) fn said(&mut self, slot: usize, refused: u32, unanswered: u32) -> u32 {
        let agent = self.agents[slot];
        let s = &mut self.slots[slot];
        s.refused = s.refused.max(refused);
        let more = unanswered.saturating_sub(s.unanswered_last);
        if more > 0 {
            s.unanswered_last = unanswered;
            match self.unanswered.iter_mut().find(|(a, _)| *a == agent) {
                Some((_, n)) => *n += more,
                None => self.unanswered.push((agent, more)),
            }
        }
        more
    }

    /// What each slot's processes said they refused, in slot order.
    pub(crate) fn refused_by(&self) -> Vec<(AgentId, u32)> {
        let of = |(a, s): (&AgentId, &Slot)| (*a, s.refused.saturating_add(s.refused_before));
        self.agents.iter().zip(&self.slots).map(of).collect()
    }

    /// `world_refused` and what every slot's processes said they refused.
    pub(crate) fn refused(&self, world_refused: u32) -> u32 {
        let agents = self
            .slots
            .iter()
            .flat_map(|s| [s.refused, s.refused_before]);
        agents.fold(world_refused, |sum, n| sum.saturating_add(n))
    }
}

#[cfg(test)]
#[path = "roster_tests.rs"]
mod tests;
