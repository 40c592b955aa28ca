//! What an agent does in each phase the world signals: the model's part is
//! `hgmp_engine::host` (through `Agent`), the part here is reading and checking what the world
//! and the other agents sent, and sending the answer.

use super::AgentProcess;
use super::gatherer::serve_requests;
use super::peers::IpcPeers;
use crate::error::IpcError;
use hgmp_engine::host::{self, Agent};
use hgmp_model::messages::{AgentId, Announcement, AssignedTask, MapShare, Readiness, Settlement};
use hgmp_proto::agent_to_world::{self, ToWorld};
use hgmp_proto::convert::{self, Board};
use hgmp_proto::gatherer_to_gatherer;
use hgmp_proto::gatherer_to_hunter;
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, Phase, phase};
use hgmp_shm::{S, Sub, fits};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use tracing::{info, warn};

/// What an agent read from a tick's board: its announcements and map shares.
#[derive(Debug, Default)]
pub(super) struct BoardRead {
    board: Vec<Announcement>,
    shares: Vec<MapShare>,
}

/// The node each slot joined from, as the world last published it in `obs`: the last sample
/// of the observations (one per slot, then what is handed back), held until the next one (read
/// in place, not copied: 500 agents each copying 500 entries a tick read 30 MB a tick).
#[derive(Debug, Default)]
pub(super) struct Nodes(Option<Sample<S, [ObservationWire], ()>>);

impl Nodes {
    /// The node `slot` joined from (0: none).
    pub(super) fn of(&self, slot: u32) -> u128 {
        self.0
            .as_ref()
            .and_then(|s| s.payload().get(slot as usize))
            .map_or(0, |w| convert::node_from_wire(w.node))
    }
}

/// Entries of an observation for this agent after its own.
#[derive(Default)]
struct Extras {
    recovered: Vec<AssignedTask>,
    settled: Vec<Settlement>,
    assigned: Vec<AssignedTask>,
}

/// Whether `node` is the node the agent of `slot` joined from (as the world said in `obs`).
fn joined_from(nodes: &Nodes, slot: u32, node: u128) -> bool {
    let n = nodes.of(slot);
    n != 0 && n == node
}

/// Whether phase 4's list of the hunters involved (the latest sample of `board` that is one)
/// names `slot`; true if there is none for `tick` (then the hunter reads its readiness).
fn involved(
    board: &mut Sub<[BoardItem]>,
    mission: u64,
    tick: u32,
    slot: u32,
) -> Result<bool, IpcError> {
    let mut listed = true;
    while let Some(s) = board
        .receive()
        .map_err(|e| IpcError::iox("receiving the involved", e))?
    {
        let items = s.payload();
        let kind = world_to_agent::kind::BOARD;
        if convert::is_involved_list(items)
            && items
                .iter()
                .all(|w| fits(&w.header, mission, kind, Some(tick)))
        {
            listed = items.iter().any(|w| w.agent == slot);
        }
    }
    Ok(listed)
}

impl AgentProcess {
    pub(super) fn observe(&mut self, p: Phase) -> Result<(), IpcError> {
        let tick = p.header.tick;
        let mut mine = None;
        let mut extras = Extras::default();
        while let Some(s) = self
            .ports
            .obs_sub
            .receive()
            .map_err(|e| IpcError::iox("receiving observations", e))?
        {
            let items = s.payload();
            if items.len() != p.items as usize {
                continue;
            }
            // A sample of another tick (an agent back from a stop reads what it missed): not
            // this tick's, and not refused either.
            let kind = world_to_agent::kind::OBSERVATION;
            if !items
                .get(self.slot as usize)
                .is_some_and(|w| fits(&w.header, self.mission, kind, Some(tick)))
            {
                continue;
            }
            if matches!(self.agent, Agent::Hunter(_)) {
                // Whom not to ask in phase 4: gatherers the world counts out this tick.
                let gatherers = &self.agents;
                self.gatherers_away.clear();
                self.gatherers_away.extend(
                    items
                        .iter()
                        .zip(gatherers)
                        .filter(|(_, a)| a.role == hgmp_model::messages::Role::Gatherer)
                        .map(|(w, _)| w.status != world_to_agent::status::MEMBER),
                );
            }
            let mut hold_nodes = false;
            if let Some(w) = items.get(self.slot as usize) {
                let kind = world_to_agent::kind::OBSERVATION;
                if fits(&w.header, self.mission, kind, Some(tick)) && w.agent == self.slot {
                    self.timings.handled("observation", w.header.sent_ns);
                    mine = Some(*w);
                    // Entries after the agents' own (tasks handed back, the notary's word) do
                    // not change whose node is whose.
                    hold_nodes = items.len() >= self.agents.len();
                }
            }
            extras = self.extras(&items[self.agents.len().min(items.len())..], tick);
            if hold_nodes {
                self.nodes = Nodes(Some(s));
            }
        }
        if let Some(w) = mine {
            if w.status == world_to_agent::status::LOST {
                return self.start_afresh(tick);
            }
            self.taken_in(&w, tick, extras.recovered.len())?;
        }
        match mine.map(|w| convert::observation_from_wire(&w)) {
            Some(Ok(mut obs)) => {
                obs.recovered = extras.recovered;
                obs.settled = extras.settled;
                obs.assigned = extras.assigned;
                if self.agent.observe(&obs).is_err() {
                    self.refused += 1;
                }
            }
            Some(Err(e)) => {
                warn!(tick, "refused an observation: {e}");
                self.refused += 1;
            }
            // Not taken in (a JOIN of this process not answered yet, a phase of an older
            // tick): the world expects nothing of it, and would refuse what it sent.
            None if !self.member => return Ok(()),
            None => {
                warn!(tick, "no observation for this tick");
                self.refused += 1;
            }
        }
        if self.fuse {
            // Phase 2 needs nothing but this agent's own observation.
            self.announce(tick)
        } else {
            self.done(tick, phase::OBSERVE)
        }
    }

    /// The entries of an observation after the agents' own that are this agent's: tasks handed
    /// back to a gatherer that rejoined, the notary's word, tasks the world assigned. An entry
    /// of no known kind, or of another mission or tick, is refused.
    fn extras(&mut self, entries: &[ObservationWire], tick: u32) -> Extras {
        let mut out = Extras::default();
        let known = [
            world_to_agent::kind::RECOVERED,
            world_to_agent::kind::SETTLED,
            world_to_agent::kind::ASSIGNED,
        ];
        for w in entries {
            let kind = w.header.kind;
            if !known.contains(&kind) || !fits(&w.header, self.mission, kind, Some(tick)) {
                self.refused += 1;
            } else if w.agent == self.slot {
                let took = if kind == world_to_agent::kind::RECOVERED {
                    convert::recovered_from_wire(w).map(|r| out.recovered.push(r))
                } else if kind == world_to_agent::kind::ASSIGNED {
                    convert::recovered_from_wire(w).map(|r| out.assigned.push(r))
                } else {
                    convert::settled_from_wire(w).map(|s| out.settled.push(s))
                };
                if let Err(e) = took {
                    warn!(tick, "refused an entry of the observation: {e}");
                    self.refused += 1;
                }
            }
        }
        out
    }

    /// This agent's own entry of the observation says it is a member: taken in (again), unless
    /// the slot speaks through another process (this one's JOIN was refused).
    fn taken_in(
        &mut self,
        w: &ObservationWire,
        tick: u32,
        recovered: usize,
    ) -> Result<(), IpcError> {
        let bound_to = convert::node_from_wire(w.node);
        if bound_to != 0 && bound_to != self.node.id().value() {
            return Err(IpcError::SlotTaken {
                agent: self.me,
                mission: self.mission_name.clone(),
                pid: hgmp_shm::pid_of_node(self.node.config(), bound_to),
            });
        }
        if !self.member {
            if self.was_member {
                info!(agent = %self.me, tick, recovered, "taken in again");
            }
            self.member = true;
            self.was_member = true;
            self.member_since = tick;
        }
        Ok(())
    }

    pub(super) fn announce(&mut self, tick: u32) -> Result<(), IpcError> {
        let two = self.agent.announce(tick);
        let m = convert::announce_to_wire(
            self.header(tick, agent_to_world::kind::ANNOUNCE),
            &two.share,
            two.announcement.as_ref(),
            two.drop.as_ref(),
        );
        self.send(m)
    }

    pub(super) fn ready(&mut self, p: Phase) -> Result<(), IpcError> {
        let tick = p.header.tick;
        let BoardRead {
            mut board,
            mut shares,
        } = std::mem::take(&mut self.board);
        board.clear();
        shares.clear();
        let reads_shares = self.agent.reads_shares();
        while let Some(s) = self
            .ports
            .board_sub
            .receive()
            .map_err(|e| IpcError::iox("receiving the board", e))?
        {
            let items = s.payload();
            // Phase 4's list of the hunters involved (`involved`) is not a board, nor is a
            // board of another tick (read after a stop).
            let kind = world_to_agent::kind::BOARD;
            let stale = items.first().is_some_and(|w| {
                w.header.tick != tick && fits(&w.header, self.mission, kind, None)
            });
            if items.len() != p.items as usize || convert::is_involved_list(items) || stale {
                continue;
            }
            board.clear();
            shares.clear();
            board.reserve(items.len());
            shares.reserve(items.len());
            if let Some(w) = items.first() {
                self.timings.handled("board", w.header.sent_ns);
            }
            // The announcements come first: an agent that has no use for the shares after them
            // does not read them (a gatherer's board is 500 items, 32 KB, with 500 agents).
            let upto = if reads_shares {
                items.len()
            } else {
                items.partition_point(|w| w.item != world_to_agent::item::SHARE)
            };
            for w in &items[..upto] {
                if !fits(
                    &w.header,
                    self.mission,
                    world_to_agent::kind::BOARD,
                    Some(tick),
                ) {
                    self.refused += 1;
                    continue;
                }
                let agents = &self.agents;
                match convert::item_from_wire(w, |slot| agents.get(slot as usize).copied()) {
                    Ok(Board::Announcement(a)) => board.push(a),
                    Ok(Board::Share(_, s)) => shares.push(s),
                    Err(e) => {
                        warn!(tick, "refused a board item: {e}");
                        self.refused += 1;
                    }
                }
            }
        }
        let mut ready_for = hgmp_proto::NONE;
        self.receive_peers(tick)?;
        let readiness = self.agent.ready(tick, &board, &shares);
        self.board = BoardRead { board, shares };
        self.send_peers(tick)?;
        let mut sent = match readiness {
            Some(r) => {
                ready_for = r.hunter;
                self.send_readiness(tick, r)?;
                self.involved_in = Some(tick);
                true
            }
            None => false,
        };
        if let Agent::Hunter(h) = &self.agent {
            // On an imperfect network a conversation may be due without readiness this tick.
            sent |= h.talking();
        }
        if self.fuse {
            // The step this agent takes if nobody negotiates this tick (then the world skips
            // phases 4 and 5); otherwise it is asked again in phase 5.
            let s = self.agent.step(tick);
            let mut m = convert::step_to_wire(self.header(tick, agent_to_world::kind::STEP), &s)?;
            m.readiness_sent = sent as u32;
            m.ready_for = ready_for;
            m.refused = self.refused;
            m.unanswered = self.unanswered;
            self.send(m)
        } else {
            self.done(tick, phase::READY)
        }
    }

    /// Phase 3, a gatherer with a gatherer-side allocator: take in the other gatherers'
    /// messages that reached its queue (sent in an earlier tick, or this one by a quicker
    /// gatherer: each is held until it is due), from the node each sender joined from.
    fn receive_peers(&mut self, tick: u32) -> Result<(), IpcError> {
        let Some(sub) = self
            .ports
            .gatherer
            .as_mut()
            .and_then(|g| g.peer_sub.as_mut())
        else {
            return Ok(());
        };
        let gatherer_slot = |g: u32| self.opener.params.slot_of(AgentId::gatherer(g));
        while let Some(s) = sub
            .receive()
            .map_err(|e| IpcError::iox("receiving peer messages", e))?
        {
            let items = s.payload();
            let node = s.header().node_id().value();
            let Some(first) = items.first() else {
                // An honest gatherer never publishes an empty slice.
                self.refused += 1;
                continue;
            };
            let kind = gatherer_to_gatherer::kind::PEER;
            let sent = first.header.tick;
            let fits_all = items
                .iter()
                .all(|w| fits(&w.header, self.mission, kind, None) && w.header.tick == sent);
            // Only this tick's or earlier ones can be real.
            let from = gatherer_slot(first.from);
            if !fits_all
                || sent > tick
                || from != Some(first.header.sender)
                || !joined_from(&self.nodes, first.header.sender, node)
            {
                self.refused += 1;
                continue;
            }
            // Sent to the process this one replaces (a bridge from another host may hold them
            // while no process of this slot listens): not this state's.
            if sent < self.member_since {
                continue;
            }
            match convert::peers_from_wire(items) {
                Ok(msgs) => {
                    for m in msgs {
                        if m.to == Some(self.me.index) && self.agent.receive_peer(sent, m).is_err()
                        {
                            self.refused += 1;
                        }
                    }
                }
                Err(e) => {
                    warn!(tick, "refused peer messages: {e}");
                    self.refused += 1;
                }
            }
        }
        Ok(())
    }

    /// Phase 3: publish what this gatherer's allocator sent to other gatherers (one slice).
    fn send_peers(&mut self, tick: u32) -> Result<(), IpcError> {
        let out = self.agent.take_peer_out();
        let h = self.header(tick, gatherer_to_gatherer::kind::PEER);
        let Some(p) = self
            .ports
            .gatherer
            .as_mut()
            .and_then(|g| g.peer_pub.as_mut())
        else {
            return Ok(());
        };
        if out.is_empty() {
            return Ok(());
        }
        let items = convert::peers_to_wire(h, &out);
        p.loan_slice_uninit(items.len())
            .map_err(|e| IpcError::iox("loaning peer messages", e))?
            .write_from_fn(|i| items[i])
            .send()
            .map_err(|e| IpcError::iox("sending peer messages", e))?;
        Ok(())
    }

    fn send_readiness(&mut self, tick: u32, r: Readiness) -> Result<(), IpcError> {
        let h = self.header(tick, gatherer_to_hunter::kind::READINESS);
        let Some(g) = self.ports.gatherer.as_mut() else {
            return Ok(());
        };
        g.ready_pub
            .send_copy(convert::readiness_to_wire(h, &r))
            .map_err(|e| IpcError::iox("sending readiness", e))?;
        g.hunters.ring(&self.node, &self.opener, r.hunter);
        Ok(())
    }

    /// Phase 4 (a hunter): negotiate over the readiness of this tick. With `phase::INVOLVED`
    /// a hunter that holds none (and has no conversation due) sends nothing: the world did
    /// not wait for it.
    pub(super) fn negotiate(&mut self, tick: u32, who: u32) -> Result<(), IpcError> {
        let (Agent::Hunter(h), Some(ports)) = (&mut self.agent, self.ports.hunter.as_mut()) else {
            // Gatherers answer requests as they come; generalists do not negotiate.
            return Ok(());
        };
        if who == phase::INVOLVED && !h.talking() {
            let listed = involved(&mut self.ports.board_sub, self.mission, tick, self.slot)?;
            if !listed {
                // The world says no gatherer is ready for this hunter: nothing to read. What
                // the readiness queues hold for others stays there, to be passed over later.
                return Ok(());
            }
        }
        let mut readiness = Vec::new();
        while let Some(s) = ports
            .ready_sub
            .receive()
            .map_err(|e| IpcError::iox("receiving readiness", e))?
        {
            let w = *s.payload();
            let node = s.header().node_id().value();
            // Readiness for other hunters first: queues skipped in ticks this hunter was not
            // involved in still hold theirs, of earlier ticks.
            if w.hunter != h.id() {
                continue;
            }
            let kind = gatherer_to_hunter::kind::READINESS;
            if !fits(&w.header, self.mission, kind, Some(tick)) {
                self.refused += 1;
                continue;
            }
            // The sender must be the gatherer it names, publishing from the node it joined from.
            let from = self.opener.params.slot_of(AgentId::gatherer(w.gatherer));
            if from != Some(w.header.sender) || !joined_from(&self.nodes, w.header.sender, node) {
                self.refused += 1;
                continue;
            }
            self.timings.handled("readiness", w.header.sent_ns);
            readiness.push(convert::readiness_from_wire(&w));
        }
        if who == phase::INVOLVED && readiness.is_empty() && !h.talking() {
            return Ok(());
        }
        self.involved_in = Some(tick);
        let away = self.gatherers_away.clone();
        let mut peers = IpcPeers {
            mission: self.mission,
            slot: self.slot,
            tick,
            ports,
            node: &self.node,
            nodes: &self.nodes,
            opener: &self.opener,
            waiter: &mut self.ports.waiter,
            deadline: self.reply_deadline,
            timings: &self.timings,
            refused: 0,
            unanswered: 0,
            away,
            answered: Vec::new(),
            silent: Vec::new(),
        };
        let (report, refused) = host::negotiate(h, &mut readiness, &mut peers);
        self.refused += refused + peers.refused;
        self.unanswered += peers.unanswered;
        let silent = std::mem::take(&mut peers.silent);
        let mut m = match report {
            Some(r) => {
                convert::report_to_wire(self.header(tick, agent_to_world::kind::REPORT), &r)?
            }
            None => {
                let mut m = ToWorld::new(self.header(tick, agent_to_world::kind::DONE));
                m.pid_or_phase = phase::NEGOTIATE;
                m
            }
        };
        if m.set_silent(&silent) {
            warn!(
                tick,
                silent = silent.len(),
                "more gatherers fell silent than a report names"
            );
        }
        self.send(m)
    }

    /// Phase 5: step again after the negotiation (with `phase::INVOLVED` only if this agent
    /// took part in it; the others' steps of phase 3 stand).
    pub(super) fn step(&mut self, tick: u32, who: u32) -> Result<(), IpcError> {
        if who == phase::INVOLVED && self.involved_in != Some(tick) {
            return Ok(());
        }
        self.agent.end_negotiation();
        let s = self.agent.step(tick);
        let mut m = convert::step_to_wire(self.header(tick, agent_to_world::kind::STEP), &s)?;
        m.refused = self.refused;
        m.unanswered = self.unanswered;
        self.send(m)
    }

    /// A gatherer answers every pending request; true if there was one.
    pub(super) fn serve_requests(&mut self) -> Result<bool, IpcError> {
        let (Agent::Gatherer(g), Some(ports)) = (&mut self.agent, self.ports.gatherer.as_mut())
        else {
            return Ok(false);
        };
        let (params, nodes) = (&self.opener.params, &self.nodes);
        // The hunter a request names, from the node that hunter joined from: nobody speaks for
        // another agent.
        let may_ask = |w: &hgmp_proto::hunter_to_gatherer::RequestWire, node| {
            params.slot_of(AgentId::hunter(w.hunter)) == Some(w.header.sender)
                && joined_from(nodes, w.header.sender, node)
        };
        let hunters = &mut ports.hunters;
        let (node, opener) = (&self.node, &self.opener);
        let (answers, crash_after) = (&mut self.answers, self.behaviour.crash_after_answers);
        let served = serve_requests(
            &ports.server,
            self.mission,
            self.slot,
            may_ask,
            |hunter, req| {
                if crash_after == Some(*answers) {
                    crash_mid_negotiation(*answers);
                }
                *answers += 1;
                g.answer(hunter, req).map_err(|_| ())
            },
            |hunter| hunters.ring(node, opener, hunter),
            &self.timings,
        )?;
        self.refused += served.refused;
        Ok(served.requests > 0)
    }
}

/// `Behaviour::crash_after_answers`: end this process as an outside SIGKILL would.
fn crash_mid_negotiation(answers: u32) {
    warn!(answers, "fault: kill (by itself, mid-negotiation)");
    if let Err(e) = nix::sys::signal::raise(nix::sys::signal::Signal::SIGKILL) {
        warn!("the kill failed: {e}; aborting");
    }
    std::process::abort();
}
