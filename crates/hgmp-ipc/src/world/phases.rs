//! [`IpcWorld`] as the engine's `Transport`: each phase publishes its data, signals the phase
//! and waits at the barrier; with fused phases (`runtime.fuse_phases`) the replies of phases 2
//! and 5 come with those of phases 1 and 3, and phases 4 and 5 are skipped when no gatherer is
//! ready.

use super::{IpcWorld, other};
use crate::supervise::{Begun, WorldLine};
use hgmp_engine::transport::{Announced, Transport, TransportError};
use hgmp_model::faults::Cut;
use hgmp_model::messages::{
    AgentId, Announcement, MapShare, NegotiationReport, Observation, Role, Step,
};
use hgmp_model::metrics::Report;
use hgmp_model::world::TickEvent;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::convert;
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, phase};
use hgmp_shm::Pub;
use tracing::warn;

impl IpcWorld {
    /// A message of `slot` that does not decode: refused, counted, named in the log.
    fn refuse(&mut self, slot: usize, what: &str, e: impl std::fmt::Display) {
        let agent = self.roster.agent(slot);
        warn!(%agent, "refused {what}: {e}");
        self.refusals.joined(agent);
    }

    /// Tell the launcher of a slot taken in this tick (the model keeps the record of it).
    fn rejoined(&mut self, tick: u32, slot: usize, recovered: u32) {
        let agent = self.roster.agent(slot);
        let line = WorldLine::Rejoined {
            agent,
            tick,
            recovered,
        };
        if let Some(s) = &self.supervisor {
            s.say(&line);
        }
    }

    /// The replies of a barrier, decoded by `decode`; what does not decode is refused.
    fn decode<T, E: std::fmt::Display>(
        &mut self,
        got: &[Option<ToWorld>],
        what: &str,
        mut decode: impl FnMut(&ToWorld, AgentId) -> Result<T, E>,
    ) -> Vec<T> {
        let mut out = Vec::new();
        for (slot, m) in got.iter().enumerate() {
            let Some(m) = m else { continue };
            match decode(m, self.roster.agent(slot)) {
                Ok(v) => out.push(v),
                Err(e) => self.refuse(slot, what, e),
            }
        }
        out
    }
}

impl IpcWorld {
    /// The agents a negotiation involves this tick, by slot, from the replies to READY (fused
    /// phases): every hunter a gatherer sent readiness to, that gatherer, and a hunter with a
    /// conversation due. None when a live agent's reply is missing (it may have sent
    /// readiness) or names no hunter of the mission: then everyone acts.
    fn involved(&self) -> Option<Vec<bool>> {
        let want = self.roster.expected(|_| true);
        let mut inv = vec![false; self.roster.len()];
        for (slot, m) in self.pending_steps.iter().enumerate() {
            let Some(m) = m else {
                if want[slot] {
                    return None;
                }
                continue;
            };
            if m.readiness_sent == 0 {
                continue;
            }
            inv[slot] = true;
            if self.roster.agent(slot).role == Role::Gatherer {
                inv[self.roster.slot_of(AgentId::hunter(m.ready_for))?] = true;
            }
        }
        Some(inv)
    }

    /// The agents of the slots `sel` selects, in slot order (`AgentId`'s order).
    fn agents_of(&self, sel: &[bool]) -> Vec<AgentId> {
        (0..sel.len())
            .filter(|&s| sel[s])
            .map(|s| self.roster.agent(s))
            .collect()
    }
}

/// Publish `items` as one sample of a slice service.
fn publish_slice<T>(p: &Pub<[T]>, items: &[T], what: &str) -> Result<(), TransportError>
where
    T: Copy + std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static,
{
    p.loan_slice_uninit(items.len())
        .map_err(|e| other(&format!("loaning {what}"), e))?
        .write_from_fn(|i| items[i])
        .send()
        .map_err(|e| other(&format!("sending {what}"), e))?;
    Ok(())
}

impl Transport for IpcWorld {
    fn begin_tick(&mut self, tick: u32) -> Result<Vec<TickEvent>, TransportError> {
        self.tick = tick;
        // Every tick, not only when the world waits: with quick agents it may never block.
        self.check_stop()?;
        let begun = match &mut self.supervisor {
            Some(s) if s.per_tick() => {
                let node = &self.node;
                s.begin(tick, || hgmp_shm::termination_requested(node))
            }
            _ => Ok(Begun::default()),
        };
        let begun = begun.map_err(|why| self.stop(why))?;
        // The launcher's word on processes that exited comes before its `go`, and `take_in`
        // reads it first: a death before the tick is seen in this tick.
        self.start_events(tick, begun)
    }

    fn observe(
        &mut self,
        tick: u32,
        observations: Vec<(AgentId, Observation)>,
    ) -> Result<(), TransportError> {
        self.kill_planned(Cut::Announce);
        let h = self.header(tick, world_to_agent::kind::OBSERVATION);
        let mut wires: Vec<ObservationWire> = observations
            .iter()
            .enumerate()
            .map(|(slot, (_, o))| {
                let mut w = convert::observation_to_wire(h, slot as u32, o);
                if self.roster.is_lost(slot) {
                    w.status = world_to_agent::status::LOST;
                } else if self.roster.is_absent(slot) {
                    w.status = world_to_agent::status::ABSENT;
                }
                // Who may speak for each slot: agents check readiness and requests against it.
                w.node = convert::node_to_wire(self.roster.node(slot).unwrap_or(0));
                w
            })
            .collect();
        for (slot, (_, o)) in observations.iter().enumerate() {
            wires.extend(
                o.settled
                    .iter()
                    .map(|s| convert::settled_to_wire(h, slot as u32, s)),
            );
            wires.extend(
                o.assigned
                    .iter()
                    .map(|a| convert::assigned_to_wire(h, slot as u32, a)),
            );
        }
        for (slot, _) in self.roster.take_rejoined() {
            let recovered = &observations[slot].1.recovered;
            wires.extend(
                recovered
                    .iter()
                    .map(|r| convert::recovered_to_wire(h, slot as u32, r)),
            );
            self.rejoined(tick, slot, recovered.len() as u32);
        }
        publish_slice(&self.obs_pub, &wires, "obs")?;
        self.signal(tick, phase::OBSERVE, wires.len() as u32)?;
        if self.fuse {
            self.pending_announce =
                self.barrier(tick, phase::OBSERVE, &[kind::ANNOUNCE], |_| true)?;
        } else {
            self.barrier(tick, phase::OBSERVE, &[kind::DONE], |_| true)?;
        }
        Ok(())
    }

    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError> {
        let got = if self.fuse {
            std::mem::take(&mut self.pending_announce)
        } else {
            self.signal(tick, phase::ANNOUNCE, 0)?;
            self.barrier(tick, phase::ANNOUNCE, &[kind::ANNOUNCE], |_| true)?
        };
        let mut out = Announced::default();
        for (share, a, d) in self.decode(&got, "an announcement", convert::announce_from_wire) {
            out.push(share, a, d);
        }
        Ok(out)
    }

    fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Result<(), TransportError> {
        self.kill_planned(Cut::Ready);
        let h = self.header(tick, world_to_agent::kind::BOARD);
        // Slots are in sender order, which is `AgentId`'s order: a binary search finds one.
        let slot_of = |id: AgentId| self.roster.slot_of(id).map_or(u32::MAX, |i| i as u32);
        let items: Vec<BoardItem> = board
            .iter()
            .map(|a| convert::announcement_to_item(h, a))
            .chain(
                shares
                    .iter()
                    .map(|s| convert::share_to_item(h, slot_of(s.from), s)),
            )
            .collect();
        publish_slice(&self.board_pub, &items, "board")?;
        if let Some(f) = &mut self.team_field {
            f.publish(tick, shares);
        }
        self.signal(tick, phase::READY, items.len() as u32)?;
        if self.fuse {
            self.pending_steps = self.barrier(tick, phase::READY, &[kind::STEP], |_| true)?;
            // An agent that missed the deadline may have sent readiness: play safe.
            self.readiness_sent = self
                .pending_steps
                .iter()
                .any(|m| m.is_none_or(|m| m.readiness_sent != 0));
            self.involved = if self.readiness_sent && self.perfect_network {
                self.involved()
            } else {
                None
            };
        } else {
            self.barrier(tick, phase::READY, &[kind::DONE], |_| true)?;
        }
        Ok(())
    }

    fn negotiate(&mut self, tick: u32) -> Result<Vec<NegotiationReport>, TransportError> {
        self.kill_planned(Cut::Negotiate);
        if self.fuse && !self.readiness_sent {
            // Nobody is ready and no hunter has a conversation due (imperfect networks):
            // nobody negotiates, and the steps sent with phase 3 stand.
            return Ok(Vec::new());
        }
        let hunter = |slot: usize| self.roster.agent(slot).role == Role::Hunter;
        let (items, wake): (u32, Vec<bool>) = match &self.involved {
            Some(inv) => (
                phase::INVOLVED,
                (0..inv.len()).map(|s| inv[s] && hunter(s)).collect(),
            ),
            None => (
                phase::EVERYONE,
                (0..self.roster.len()).map(hunter).collect(),
            ),
        };
        let chosen = self.agents_of(&wake);
        if items == phase::INVOLVED {
            // Who is involved, so that the others need not look at readiness at all (a hunter's
            // readiness subscriber has a queue per gatherer: 167 to look at with 500 agents).
            let h = self.header(tick, world_to_agent::kind::BOARD);
            let mut list: Vec<BoardItem> = (0..wake.len())
                .filter(|&s| wake[s])
                .map(|s| convert::involved_to_item(h, s as u32))
                .collect();
            if list.is_empty() {
                list.push(convert::involved_to_item(h, hgmp_proto::NONE));
            }
            publish_slice(&self.board_pub, &list, "the involved")?;
        }
        self.signal_to(tick, phase::NEGOTIATE, items, &wake)?;
        let mut got = self.barrier(tick, phase::NEGOTIATE, &[kind::DONE, kind::REPORT], |a| {
            chosen.binary_search(&a).is_ok()
        })?;
        self.note_silent(&got);
        for m in &mut got {
            *m = m.filter(|m| m.header.kind == kind::REPORT);
        }
        Ok(self.decode(&got, "a report", |m, a| {
            convert::report_from_wire(m, a.index)
        }))
    }

    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError> {
        self.kill_planned(Cut::Move);
        let mut got = if self.fuse && !self.readiness_sent {
            std::mem::take(&mut self.pending_steps)
        } else if let Some(inv) = self.involved.take() {
            // Only the agents a negotiation involved step again; the others' steps of phase 3
            // stand (nothing changed for them since).
            let chosen = self.agents_of(&inv);
            self.signal_to(tick, phase::MOVE, phase::INVOLVED, &inv)?;
            let mut got = self.barrier(tick, phase::MOVE, &[kind::STEP], |a| {
                chosen.binary_search(&a).is_ok()
            })?;
            let fused = std::mem::take(&mut self.pending_steps);
            for ((g, f), i) in got.iter_mut().zip(fused).zip(&inv) {
                if !i {
                    *g = f;
                }
            }
            got
        } else {
            self.signal(tick, phase::MOVE, phase::EVERYONE)?;
            self.barrier(tick, phase::MOVE, &[kind::STEP], |_| true)?
        };
        self.drop_cut_steps(&mut got);
        for slot in (0..got.len()).filter(|&s| got[s].is_none()) {
            // Not used, whether it never came or its agent was found dead before the barrier:
            // an agent lost in this tick is lost before its move.
            self.note_missing(slot, 5);
        }
        let excused = self
            .plan_cuts
            .iter()
            .any(|&(s, c)| c <= Cut::Negotiate && self.roster.agent(s).role == Role::Gatherer);
        for (slot, m) in got.iter().enumerate() {
            if let Some(m) = m {
                let more = self.roster.said(slot, m.refused, m.unanswered);
                if excused && more > 0 {
                    self.roster.excuse_unanswered(self.roster.agent(slot), more);
                }
            }
        }
        Ok(self.decode(&got, "a step", |m, a| {
            convert::step_from_wire(m).map(|s| (a, s))
        }))
    }

    fn finish(&mut self, report: &Report) -> Result<(), TransportError> {
        self.signal(report.mission.ticks, phase::FINISH, 0)
    }

    fn take_lost(&mut self) -> Vec<TickEvent> {
        self.end_events()
    }

    /// What the world refused (and its bridge to other hosts), and what the agents said they
    /// refused.
    fn refused_messages(&self) -> u32 {
        let bridge = self.away.refused();
        let n = self
            .roster
            .refused(self.refusals.total().saturating_add(bridge));
        self.refused_told.set(n);
        n
    }
}
