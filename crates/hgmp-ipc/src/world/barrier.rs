//! The world's waits: for every agent's JOIN before the start, for every live agent's message
//! of a phase (the barrier), and for restarted agents at the start of a tick. Each reads `up`,
//! keeps what fits, counts what does not, looks for dead processes and stop requests, and
//! waits at the world's door (its bell) between; the roster decides who is expected and who is lost.

use super::{DEAD_CHECK, DRAIN_BUDGET, IpcWorld, other};
use crate::error::IpcError;
use hgmp_engine::transport::TransportError;
use hgmp_model::messages::AgentId;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::world_to_agent::phase;
use hgmp_shm::ProcId;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

/// One barrier's state: the phase it waits in, whom it waits for, what came.
struct Round<'k> {
    tick: u32,
    p: u32,
    kinds: &'k [u16],
    want: Vec<bool>,
    got: Vec<Option<ToWorld>>,
    missing: usize,
    start_ns: u64,
}

impl IpcWorld {
    /// Wait until every agent has joined, or name the missing ones when `timeout` passed with
    /// no new join (a large team on few cores takes longer to start than `timeout`, but it
    /// keeps joining). A process that dies after its JOIN (the launcher says so, or the kernel
    /// has it no more) frees its slot for the next process of that agent (the launcher's
    /// restart, or one started by hand).
    pub fn wait_for_joins(&mut self, timeout: Duration) -> Result<(), IpcError> {
        let mut end = Instant::now() + timeout;
        loop {
            if let Some(why) = self.must_stop() {
                return Err(IpcError::Stopped(why.to_string()));
            }
            // The launcher's word at every wake; the kernel's and iceoryx2's looks (a file
            // a slot) every `NODE_LIST`, not at each of 500 joins.
            let due = self.node_list_due();
            let exited = if due {
                self.exited()
            } else {
                self.launcher_deaths()
            };
            for slot in exited {
                self.unbind(slot);
            }
            self.roster.forget_unjoined(|_| true);
            if due {
                for slot in self.dead_nodes() {
                    self.unbind(slot);
                }
            }
            while let Some(s) = self
                .up_sub
                .receive()
                .map_err(|e| IpcError::iox("receiving on up", e))?
            {
                let m = *s.payload();
                let node = s.header().node_id().value();
                // First join wins: a JOIN for a slot that joined from another node is forged,
                // unless the process that joined first is dead.
                let Some(slot) = self
                    .join_slot(&m)
                    .filter(|&slot| self.roster.may_join(slot, node, ProcId::alive))
                else {
                    self.refuse_join(&m, node);
                    continue;
                };
                let first = !self.roster.from_joined(slot, node);
                let pid = m.pid_or_phase;
                if !self.roster.bind(slot, node, pid, ProcId::of(pid)) {
                    debug!(agent = %self.roster.agent(slot), "a join from a process that is gone");
                    continue;
                }
                if first {
                    info!(agent = %self.roster.agent(slot), pid, "joined");
                    end = Instant::now() + timeout;
                }
            }
            if self.roster.all_joined() {
                // A last look before the start: a process that died right after its JOIN
                // frees its slot now, not as a loss in the first tick.
                let dead: Vec<usize> = self.exited().into_iter().chain(self.dead_nodes()).collect();
                self.roster.forget_unjoined(|_| true);
                if dead.is_empty() {
                    return Ok(());
                }
                for slot in dead {
                    self.unbind(slot);
                }
                continue;
            }
            if Instant::now() >= end {
                let missing: Vec<String> = self
                    .roster
                    .missing()
                    .iter()
                    .map(|a| a.to_string())
                    .collect();
                return Err(IpcError::JoinTimeout {
                    timeout_ms: timeout.as_millis() as u64,
                    missing: missing.join(", "),
                });
            }
            self.waiter.wait(Duration::from_millis(50));
        }
    }

    /// Counted, not logged at warn: a flood of forged joins must not fill a log pipe and block
    /// the world.
    fn refuse_join(&mut self, m: &ToWorld, node: u128) {
        let pid = (m.pid_or_phase != 0).then_some(m.pid_or_phase);
        self.refused_from(node, m.header.sender, pid);
        debug!(sender = m.header.sender, "refused a join message");
    }

    /// Keep a JOIN that came during a phase for the start of the next tick (a lost agent
    /// coming back); any other join is refused.
    fn stash_join(&mut self, m: &ToWorld, node: u128) {
        let slot = self.join_slot(m);
        if !self.roster.stash_join(slot, node, m.pid_or_phase) {
            self.refuse_join(m, node);
        }
    }

    /// Read what waits on `up` outside a phase: JOINs are kept for the start of the tick,
    /// anything else (a late reply to the last tick, or noise) is refused.
    fn read_joins(&mut self) -> Result<(), TransportError> {
        while let Some(s) = self
            .up_sub
            .receive()
            .map_err(|e| other("receiving on up", e))?
        {
            let m = *s.payload();
            let node = s.header().node_id().value();
            if m.header.kind == kind::JOIN {
                self.stash_join(&m, node);
            } else {
                self.refused_from(node, m.header.sender, None);
            }
        }
        Ok(())
    }

    /// The start of tick `tick`: wait for the agents the launcher restarted (`expected`) to
    /// join, take in every lost slot that asked to come back, and end the mission if nobody is
    /// left. The agents taken in, in slot order.
    pub(super) fn take_in(
        &mut self,
        tick: u32,
        expected: &[AgentId],
    ) -> Result<Vec<AgentId>, TransportError> {
        let mut back = Vec::new();
        let end = Instant::now() + self.join_timeout;
        let mut all_lost_since: Option<Instant> = None;
        loop {
            self.launcher_dead();
            self.read_joins()?;
            back.extend(self.roster.admit(tick, ProcId::of));
            let died = self.roster.died_unjoined();
            let waiting: Vec<&AgentId> = expected
                .iter()
                .filter(|a| !back.contains(a) && !died.contains(a))
                .collect();
            for a in expected.iter().filter(|a| died.contains(a)) {
                warn!(agent = %a, tick, "a restarted agent died before it joined");
            }
            self.roster.forget_unjoined(|a| expected.contains(a));
            let all_lost = self.roster.all_lost();
            if waiting.is_empty() && !all_lost {
                break;
            }
            if all_lost && waiting.is_empty() {
                // Nobody is left to run the mission. A launcher that restarts agents says
                // `stop` when none will come back; otherwise wait for one to join again.
                let per_tick = self.supervisor.as_ref().is_some_and(|s| s.per_tick());
                let since = *all_lost_since.get_or_insert_with(Instant::now);
                if per_tick {
                    break;
                }
                if self.supervisor.is_some() || since.elapsed() >= self.join_timeout {
                    let last = self.roster.losses.last().map(|l| (l.agent, l.tick));
                    return Err(self.stop(crate::error::Stop::AllLost { last }));
                }
            }
            if Instant::now() >= end && !waiting.is_empty() {
                for a in waiting {
                    warn!(agent = %a, tick, "a restarted agent did not join in time");
                }
                break;
            }
            self.waiter.wait(Duration::from_millis(50));
            self.check_stop()?;
        }
        self.roster.mark_restarted(expected);
        back.sort();
        Ok(back)
    }

    /// Collect one message of `kinds` from every slot that `expected` selects, for this tick,
    /// until the phase deadline. Returns the messages by slot.
    pub(super) fn barrier(
        &mut self,
        tick: u32,
        p: u32,
        kinds: &[u16],
        expected: impl Fn(AgentId) -> bool,
    ) -> Result<Vec<Option<ToWorld>>, TransportError> {
        let n = self.roster.len();
        let got: Vec<Option<ToWorld>> = vec![None; n];
        let want = self.roster.expected(expected);
        let wanted = want.clone();
        let missing = want.iter().filter(|&&w| w).count();
        // Slots found dead: given up on after one more read of `up` (what they sent before
        // they died is used).
        let mut dying: Vec<usize> = Vec::new();
        let start = Instant::now();
        let start_ns = self.timings.stamp();
        if let Some(e) = &mut self.exits {
            e.sync(self.roster.watched_pids());
        }
        let end = start + self.deadline;
        let mut next_dead_check = start + DEAD_CHECK;
        let mut exit_seen = false;
        self.tick = tick;
        let mut r = Round {
            tick,
            p,
            kinds,
            want,
            got,
            missing,
            start_ns,
        };
        while r.missing > 0 {
            let flooded = self.drain(&mut r)?;
            for slot in std::mem::take(&mut dying) {
                if r.want[slot] && r.got[slot].is_none() {
                    r.want[slot] = false;
                    r.missing -= 1;
                }
            }
            if r.missing == 0 {
                break;
            }
            let now = Instant::now();
            if now - start < self.spin {
                std::hint::spin_loop();
                continue;
            }
            if now >= next_dead_check {
                // A process that died is seen at once (iceoryx2's dead-node detection, the
                // launcher, the kernel): stop waiting for it rather than for the deadline.
                next_dead_check = now + DEAD_CHECK;
                self.check_stop()?;
                dying = self.find_dead(std::mem::take(&mut exit_seen));
                if dying
                    .iter()
                    .any(|&slot| r.want[slot] && r.got[slot].is_none())
                {
                    continue;
                }
            }
            if now >= end {
                self.missed(tick, p, &r.want, &r.got);
                break;
            }
            if flooded {
                // More may be waiting (a flood): read on rather than wait for a notification.
                continue;
            }
            self.waiter.idle((end - now).min(DEAD_CHECK));
            if self.exits.as_ref().is_some_and(|e| e.take_exited()) {
                // A process exited: look at once rather than at the next periodic look.
                debug!("a watched process exited");
                next_dead_check = Instant::now();
                exit_seen = true;
            }
            self.check_stop()?;
        }
        if start_ns != 0 {
            let name = format!("phase/{}", phase::name(p));
            let now = crate::timings::now_ns();
            self.timings.record(&name, now.saturating_sub(start_ns));
        }
        // The observe barrier takes the announcements (fused) or comes right before them.
        let model_phase = (p as u8).max(2);
        for slot in (0..n).filter(|&s| wanted[s] && r.got[s].is_none()) {
            self.note_missing(slot, model_phase);
        }
        Ok(r.got)
    }

    /// Read what `up` holds for round `r`, at most DRAIN_BUDGET samples (a flood on `up` must
    /// not keep the world from its deadline): whether the budget ran out with more maybe
    /// waiting. A JOIN is stashed; a message not wanted in this phase is refused.
    fn drain(&mut self, r: &mut Round<'_>) -> Result<bool, TransportError> {
        let n = self.roster.len();
        let mut budget = DRAIN_BUDGET;
        while budget > 0
            && let Some(s) = self
                .up_sub
                .receive()
                .map_err(|e| other("receiving on up", e))?
        {
            budget -= 1;
            let m = *s.payload();
            let node = s.header().node_id().value();
            if m.header.kind == kind::JOIN {
                self.stash_join(&m, node);
                continue;
            }
            let slot = m.header.sender as usize;
            let from_joined = slot < n && self.roster.from_joined(slot, node);
            let header_ok = r
                .kinds
                .iter()
                .any(|&k| hgmp_shm::fits(&m.header, self.mission, k, Some(r.tick)));
            let phase_ok = m.header.kind != kind::DONE || m.pid_or_phase == r.p;
            if !(from_joined && header_ok && phase_ok && r.want[slot]) || r.got[slot].is_some() {
                self.refused_from(node, m.header.sender, None);
                continue;
            }
            if r.start_ns != 0 {
                self.timed_reply(slot, &m, r.start_ns);
            }
            r.got[slot] = Some(m);
            self.waiter.busy();
            self.roster.answered(slot);
            r.missing -= 1;
            if r.missing == 0 {
                break;
            }
        }
        Ok(budget == 0)
    }

    /// `--timings`: slot `slot`'s reply `m` came in a barrier that began at `start_ns`.
    fn timed_reply(&self, slot: usize, m: &ToWorld, start_ns: u64) {
        let now = crate::timings::now_ns();
        let agent = format!("agent/{}", self.roster.agent(slot));
        self.timings.record(&agent, now.saturating_sub(start_ns));
        let kind = match m.header.kind {
            kind::DONE => "done",
            kind::ANNOUNCE => "announcement",
            kind::REPORT => "negotiation_report",
            kind::STEP => "step",
            _ => "other",
        };
        self.timings.handled(kind, m.header.sent_ns);
    }

    /// The deadline of phase `p` passed: every slot wanted that did not answer missed it.
    fn missed(&mut self, tick: u32, p: u32, want: &[bool], got: &[Option<ToWorld>]) {
        let phase = phase::name(p);
        for (slot, g) in got.iter().enumerate() {
            if want[slot] && g.is_none() {
                let agent = self.roster.agent(slot);
                warn!(%agent, tick, phase, "missed the phase deadline");
                if self.roster.miss(slot, tick, phase) {
                    warn!(%agent, tick, "no reply in {} phases in a row: the mission goes on without it", super::LOST_AFTER);
                }
            }
        }
    }
}
