//! Who may speak for a slot, checked at a bridge as the agents check it, with no port and no
//! network in sight: a message from this host's shared memory must come from the node its
//! slot joined from, and a message from the network must be of this mission, for a slot that
//! is not on this host (or, on the other hosts, the world's). Whatever is refused is counted.

use hgmp_model::messages::AgentId;
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::convert;
use hgmp_proto::gatherer_to_gatherer::{self, PeerWire};
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire, ResponseWire};
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use hgmp_proto::world_to_agent::ObservationWire;

/// Where readiness from another host goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ReadyRoute {
    /// Nowhere: refused, or this host's own gatherer's coming back.
    Drop,
    /// To the hunter here, published by the proxy of the gatherer of this slot.
    Here(usize),
    /// On to the other hosts: the hunter is on neither (the world's host relays it).
    Relay,
}

/// Where a gatherer's slice of peer messages from another host goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PeerRoute {
    /// Published here by the proxy of the sending gatherer (its slot), if a gatherer here is
    /// among the receivers.
    pub(crate) here: Option<usize>,
    /// On to the other hosts: a receiver is on neither (the world's host relays it).
    pub(crate) relay: bool,
}

/// Most items of one slice of peer messages: the most messages a gatherer sends in a tick, each
/// of the most entries.
pub(crate) const MAX_PEER_ITEMS: usize =
    hgmp_model::limits::MAX_PEER_MESSAGES * hgmp_model::limits::MAX_PEER_ENTRIES;

/// A bridge's book of slots: who is here, who speaks for each, and what it refused.
#[derive(Debug)]
pub(crate) struct Gate {
    mission: u64,
    params: Params,
    /// By slot: the agent runs on this host.
    here: Vec<bool>,
    /// By slot: the node that may speak for it on this host's shared memory (0: none yet).
    pub(crate) nodes: Vec<u128>,
    /// By slot: the node of the proxy that stands in here for an agent elsewhere.
    stand_ins: Vec<Option<u128>>,
    /// Messages refused (hostile or stale input), from either side.
    pub(crate) refused: u64,
}

impl Gate {
    pub(crate) fn new(mission: u64, params: Params, here: Vec<bool>) -> Gate {
        let n = params.agents().len();
        Gate {
            mission,
            params,
            here,
            nodes: vec![0; n],
            stand_ins: vec![None; n],
            refused: 0,
        }
    }

    pub(crate) fn mission(&self) -> u64 {
        self.mission
    }

    /// The mission's slots (agents).
    pub(crate) fn slots(&self) -> usize {
        self.here.len()
    }

    pub(crate) fn is_here(&self, slot: usize) -> bool {
        self.here.get(slot).copied().unwrap_or(false)
    }

    pub(crate) fn slot(&self, id: AgentId) -> Option<usize> {
        self.params.slot_of(id).map(|s| s as usize)
    }

    /// Count one message refused.
    pub(crate) fn refuse(&mut self) {
        self.refused += 1;
    }

    /// The proxy of `slot` is the node `id`.
    pub(crate) fn stand_in(&mut self, slot: usize, id: u128) {
        if let Some(s) = self.stand_ins.get_mut(slot) {
            *s = Some(id);
        }
    }

    /// Whether a proxy stands in for `slot` here.
    pub(crate) fn stands_in(&self, slot: usize) -> bool {
        self.stand_ins.get(slot).is_some_and(Option::is_some)
    }

    /// A gatherer's readiness published here from `node`: true if it is for a hunter
    /// elsewhere and comes from the node of the gatherer it names.
    pub(crate) fn ready_from_here(&mut self, w: &ReadinessWire, node: u128) -> bool {
        let from = self.slot(AgentId::gatherer(w.gatherer));
        let to = self.slot(AgentId::hunter(w.hunter));
        let sender = w.header.sender as usize;
        // Readiness our own proxies published came from elsewhere; a hunter here reads it.
        if !self.is_here(sender) || to.is_none_or(|h| self.is_here(h)) {
            return false;
        }
        if from != Some(sender) || self.nodes.get(sender) != Some(&node) || node == 0 {
            self.refuse();
            return false;
        }
        true
    }

    /// Readiness from another host: where it goes.
    pub(crate) fn ready_route(&mut self, w: &ReadinessWire) -> ReadyRoute {
        let kind = gatherer_to_hunter::kind::READINESS;
        let from = self.slot(AgentId::gatherer(w.gatherer));
        let to = self.slot(AgentId::hunter(w.hunter));
        let ok = hgmp_shm::fits(&w.header, self.mission, kind, None)
            && from == Some(w.header.sender as usize);
        let (Some(g), Some(h), true) = (from, to, ok) else {
            self.refuse();
            return ReadyRoute::Drop;
        };
        if self.is_here(g) {
            // Our own gatherer's, back from the world's host.
            return ReadyRoute::Drop;
        }
        if !self.is_here(h) {
            return ReadyRoute::Relay;
        }
        ReadyRoute::Here(g)
    }

    /// A slice of peer messages of this mission, all from the gatherer its senders name: the
    /// sender's slot.
    fn peer_sender(&self, items: &[PeerWire]) -> Option<usize> {
        let first = items.first()?;
        let kind = gatherer_to_gatherer::kind::PEER;
        let sender = first.header.sender;
        let ok = items.len() <= MAX_PEER_ITEMS
            && self.slot(AgentId::gatherer(first.from)) == Some(sender as usize)
            && items.iter().all(|w| {
                hgmp_shm::fits(&w.header, self.mission, kind, None)
                    && w.header.sender == sender
                    && w.header.tick == first.header.tick
                    && w.from == first.from
            });
        ok.then_some(sender as usize)
    }

    /// A gatherer's peer messages published here from `node`: true if they are for gatherers
    /// elsewhere and come from the node of the gatherer they name. Slices our own proxies
    /// published came from elsewhere (not sent back); a slice no gatherer elsewhere reads stays.
    pub(crate) fn peer_from_here(&mut self, items: &[PeerWire], node: u128) -> bool {
        let sender = items.first().map(|w| w.header.sender as usize);
        if sender.is_none_or(|s| !self.is_here(s)) {
            // Empty or a proxy's: a gatherer here refuses (and counts) it itself.
            return false;
        }
        match self.peer_sender(items) {
            Some(s) if node != 0 && self.nodes.get(s) == Some(&node) => {
                items.iter().any(|w| self.gatherer_elsewhere(w.to))
            }
            _ => {
                self.refuse();
                false
            }
        }
    }

    /// Whether gatherer `j` is an agent of the mission on another host.
    fn gatherer_elsewhere(&self, j: u32) -> bool {
        self.slot(AgentId::gatherer(j))
            .is_some_and(|g| !self.is_here(g))
    }

    /// Peer messages from another host: where they go (nowhere: refused, or this host's own
    /// gatherer's coming back).
    pub(crate) fn peer_route(&mut self, items: &[PeerWire]) -> PeerRoute {
        let nowhere = PeerRoute {
            here: None,
            relay: false,
        };
        let Some(g) = self.peer_sender(items) else {
            self.refuse();
            return nowhere;
        };
        if self.is_here(g) {
            return nowhere;
        }
        let to_here = |w: &PeerWire| {
            self.slot(AgentId::gatherer(w.to))
                .is_some_and(|s| self.is_here(s))
        };
        PeerRoute {
            here: items.iter().any(to_here).then_some(g),
            relay: items.iter().any(|w| self.gatherer_elsewhere(w.to)),
        }
    }

    /// A request of this mission whose sender is the hunter it speaks for.
    fn request_fits(&self, w: &RequestWire) -> bool {
        hgmp_shm::fits(
            &w.header,
            self.mission,
            hunter_to_gatherer::kind::REQUEST,
            None,
        ) && self.slot(AgentId::hunter(w.hunter)) == Some(w.header.sender as usize)
    }

    /// A request a hunter here sent from `node` to a gatherer elsewhere: whether it may go.
    pub(crate) fn request_from_here(&mut self, w: &RequestWire, node: u128) -> bool {
        let sender = w.header.sender as usize;
        let ok = self.request_fits(w)
            && self.is_here(sender)
            && node != 0
            && self.nodes.get(sender) == Some(&node);
        if !ok {
            self.refuse();
        }
        ok
    }

    /// A request from a hunter elsewhere, on the key of gatherer `j` and hunter slot `from`:
    /// the slot of the gatherer (here) and of the hunter (elsewhere), if it may be handed on.
    pub(crate) fn request_from_away(
        &mut self,
        (j, from): (u32, usize),
        w: &RequestWire,
    ) -> Option<(usize, usize)> {
        let sender = w.header.sender as usize;
        if from != sender {
            tracing::warn!(
                slot = from,
                sender = w.header.sender,
                "refused a request that speaks for another hunter"
            );
            self.refuse();
            return None;
        }
        let gs = self.slot(AgentId::gatherer(j));
        let ok =
            self.request_fits(w) && gs.is_some_and(|g| self.is_here(g)) && !self.is_here(sender);
        match (gs, ok) {
            (Some(gs), true) => Some((gs, sender)),
            _ => {
                self.refuse();
                None
            }
        }
    }

    /// A response from the network to the request of hunter `hunter` to the gatherer of slot
    /// `gatherer`: whether it is that gatherer's answer to that hunter.
    pub(crate) fn response_fits(&mut self, w: &ResponseWire, gatherer: usize, hunter: u32) -> bool {
        let kind = gatherer_to_hunter::kind::RESPONSE;
        let ok = hgmp_shm::fits(&w.header, self.mission, kind, None)
            && w.header.sender as usize == gatherer
            && w.hunter == hunter;
        if !ok {
            self.refuse();
        }
        ok
    }

    /// Whether a frame from the network is the world's, of this mission.
    pub(crate) fn world_frame(&mut self, h: &Header) -> bool {
        let ok = h.mission == self.mission
            && h.sender == WORLD
            && h.version == hgmp_proto::PROTOCOL_VERSION;
        if !ok {
            self.refuse();
        }
        ok
    }

    /// A message of an agent on this host to the world, from `node`: kept if it comes from the
    /// node its slot joined from here (a JOIN binds the slot, unless another node that is
    /// `alive` holds it).
    pub(crate) fn keep_local(
        &mut self,
        m: ToWorld,
        node: u128,
        alive: impl Fn(u128) -> bool,
    ) -> Option<ToWorld> {
        let slot = m.header.sender as usize;
        if !self.is_here(slot) || m.header.mission != self.mission {
            self.refuse();
            return None;
        }
        let bound = self.nodes[slot];
        if m.header.kind == kind::JOIN && bound != node {
            if bound == 0 || !alive(bound) {
                self.nodes[slot] = node;
            } else {
                self.refuse();
                return None;
            }
        } else if bound != node {
            self.refuse();
            return None;
        }
        Some(m)
    }

    /// The world's observations on its own host: the node each slot joined from.
    pub(crate) fn note_nodes(&mut self, items: &[ObservationWire]) {
        for (slot, w) in items.iter().take(self.nodes.len()).enumerate() {
            if w.agent as usize == slot {
                self.nodes[slot] = convert::node_from_wire(w.node);
            }
        }
    }

    /// The world's observations for this host: who may speak for each slot here (this host's
    /// nodes, not the world's host's).
    pub(crate) fn rewrite_nodes(&self, items: &mut [ObservationWire]) {
        for (slot, w) in items.iter_mut().take(self.nodes.len()).enumerate() {
            let here = self.stand_ins[slot].unwrap_or(self.nodes[slot]);
            w.node = convert::node_to_wire(here);
        }
    }
}

#[cfg(test)]
#[path = "gate_tests.rs"]
mod tests;
