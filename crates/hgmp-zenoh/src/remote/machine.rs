//! What the bridge on a host without the world decides, without a port or a network in sight:
//! the world's frames that come down, what this host's agents send up (and the liveliness
//! tokens held for them), the world's host going out of reach and coming back, and when to let
//! go. The loop (`mod.rs`) hands it each [`Event`] and carries out each [`Action`].

use crate::codec::{CodecError, Frame};
use crate::gate::Gate;
use crate::reach::{Leave, Rejoin};
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::ReadinessWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase, phase};
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// How long the bridge waits for this host's agents to leave after the mission's end.
const LEAVE: Duration = Duration::from_secs(3);

/// How often the bridge looks for this host's agents whose node died.
const LOOK: Duration = Duration::from_millis(100);

/// What the machine asks of this host's iceoryx2 nodes.
pub(super) trait Nodes {
    /// Whether the node `id` is alive.
    fn alive(&self, id: u128) -> bool;
    /// Whether no node of this host's agents is alive any more.
    fn agents_gone(&self) -> bool;
}

/// What happened.
#[derive(Debug)]
pub(super) enum Event {
    /// A frame on `down` (or why its bytes are none).
    Down(Result<Frame, CodecError>),
    /// The world's liveliness token came (true) or went.
    World(bool),
    /// A round of the loop begins.
    Round(Instant),
    /// This host's gatherer's readiness for a hunter elsewhere (the gate let it through).
    Ready(ReadinessWire),
    /// This host's gatherer's peer messages for gatherers elsewhere (the gate let them
    /// through).
    Peer(Vec<PeerWire>),
    /// What an agent of this host tells the world, from its node.
    Local(Box<ToWorld>, u128),
    /// A round of the loop is over: whether the bridge was asked to stop.
    Idle { now: Instant, stop: bool },
}

/// What to do about it.
#[derive(Debug, PartialEq)]
pub(super) enum Action {
    /// Publish the world's phase here and ring this host's agents.
    Phase(Phase),
    /// Publish the world's observations here (their nodes are this host's).
    Obs(Vec<ObservationWire>),
    /// Publish the world's board here.
    Board(Vec<BoardItem>),
    /// Readiness from elsewhere, for the hunter here.
    Ready(ReadinessWire),
    /// Peer messages from elsewhere, for the gatherers here.
    Peer(Vec<PeerWire>),
    /// Tell this host's agents that the world ended the mission (they leave).
    Abort,
    /// Declare the liveliness token of the agent of this slot.
    Declare(usize),
    /// Drop it (the agent's node here died).
    Drop(usize),
    /// Put this frame on the `up` key of this slot.
    Up(usize, Frame),
    /// The bridge's work is done.
    Finish,
}

/// A remote host's bridge, between its events.
pub(super) struct Remote {
    rejoin: Rejoin,
    /// By slot: a token is held for the agent (or it has not joined yet).
    tokens: Vec<bool>,
    /// When the mission ended here (the world's end, or this host left it).
    ended: Option<Instant>,
    next_look: Instant,
}

impl Remote {
    /// The bridge of the slots `here`, which declared a token for each of them; `rejoin`: how
    /// it waits for the world's host when cut off.
    pub(super) fn new(here: &[bool], rejoin: Rejoin) -> Remote {
        Remote {
            rejoin,
            tokens: here.to_vec(),
            ended: None,
            next_look: Instant::now(),
        }
    }

    /// What to do about `event`, into `out` (the gate counts what is refused).
    pub(super) fn on(
        &mut self,
        gate: &mut Gate,
        nodes: &dyn Nodes,
        event: Event,
        out: &mut Vec<Action>,
    ) {
        match event {
            Event::Down(frame) => self.down(gate, frame, out),
            Event::World(true) => {
                if let Some(out) = self.rejoin.back(Instant::now()) {
                    info!(
                        ms = out.as_millis() as u64,
                        "the world's host is back: this host's agents rejoin (the world tells them they were lost)"
                    );
                }
            }
            Event::World(false) if self.ended.is_none() => match self.rejoin.cut(Instant::now()) {
                Some(why) => self.leave(why, out),
                None => warn!(
                    secs = self.rejoin.within().as_secs_f64(),
                    "the world's host is out of reach (its token went): waiting for it (--rejoin-for)"
                ),
            },
            Event::World(false) => {}
            Event::Round(now) => {
                if self.ended.is_none()
                    && let Some(why) = self.rejoin.poll(now)
                {
                    self.leave(why, out);
                }
            }
            Event::Ready(w) => {
                if gate.is_here(w.header.sender as usize) {
                    out.push(Action::Up(w.header.sender as usize, Frame::Ready(w)));
                }
            }
            Event::Peer(v) => {
                if let Some(slot) = v.first().map(|w| w.header.sender as usize)
                    && gate.is_here(slot)
                {
                    out.push(Action::Up(slot, Frame::Peer(v)));
                }
            }
            Event::Local(m, node) => self.local(gate, nodes, *m, node, out),
            Event::Idle { now, stop } => self.idle(gate, nodes, now, stop, out),
        }
    }

    /// A frame of the world's host: the world's, of this mission, or refused.
    fn down(&mut self, gate: &mut Gate, frame: Result<Frame, CodecError>, out: &mut Vec<Action>) {
        match frame {
            Ok(Frame::Phase(p)) if gate.world_frame(&p.header) => {
                // The world's own stream: its host is back, whatever its token says.
                if let Some(t) = self.rejoin.back(Instant::now()) {
                    info!(
                        ms = t.as_millis() as u64,
                        "the world's host is back (its phases come again)"
                    );
                }
                out.push(Action::Phase(p));
                if matches!(p.phase, phase::FINISH | phase::ABORT) && self.ended.is_none() {
                    self.ended = Some(Instant::now());
                }
            }
            Ok(Frame::Phase(_)) => {}
            Ok(Frame::Obs(mut v)) => {
                if v.first().is_none_or(|w| gate.world_frame(&w.header)) {
                    gate.rewrite_nodes(&mut v);
                    out.push(Action::Obs(v));
                }
            }
            Ok(Frame::Board(v)) => {
                if v.first().is_none_or(|w| gate.world_frame(&w.header)) {
                    out.push(Action::Board(v));
                }
            }
            Ok(Frame::Ready(w)) => out.push(Action::Ready(w)),
            Ok(Frame::Peer(v)) => out.push(Action::Peer(v)),
            Ok(Frame::Up(_)) => gate.refuse(),
            Err(e) => {
                warn!("refused a frame from the network: {e}");
                gate.refuse();
            }
        }
    }

    /// An agent of this host to the world: up on its slot's key if it comes from the node its
    /// slot joined from; an agent that joins again gets its token back first (the world's host
    /// clears the loss before it reads the JOIN).
    fn local(
        &mut self,
        gate: &mut Gate,
        nodes: &dyn Nodes,
        m: ToWorld,
        node: u128,
        out: &mut Vec<Action>,
    ) {
        let Some(m) = gate.keep_local(m, node, |id| nodes.alive(id)) else {
            return;
        };
        let slot = m.header.sender as usize;
        if m.header.kind == kind::JOIN && !self.tokens[slot] {
            self.tokens[slot] = true;
            out.push(Action::Declare(slot));
        }
        out.push(Action::Up(slot, Frame::Up(Box::new(m))));
    }

    /// The end of a round: drop the tokens of agents whose node here died (every [`LOOK`];
    /// several agents share this bridge under `hgmp bridge`), and let go once asked to, or
    /// once the mission is over and this host's agents left (or were given long enough).
    fn idle(
        &mut self,
        gate: &Gate,
        nodes: &dyn Nodes,
        now: Instant,
        stop: bool,
        out: &mut Vec<Action>,
    ) {
        if now >= self.next_look {
            self.next_look = now + LOOK;
            for (slot, held) in self.tokens.iter_mut().enumerate() {
                let node = gate.nodes[slot];
                if *held && node != 0 && !nodes.alive(node) {
                    info!(
                        slot,
                        "an agent of this host is gone: its liveliness token goes"
                    );
                    *held = false;
                    out.push(Action::Drop(slot));
                }
            }
        }
        let over = self
            .ended
            .is_some_and(|t| nodes.agents_gone() || now.saturating_duration_since(t) > LEAVE);
        if stop || over {
            out.push(Action::Finish);
        }
    }

    /// This host's agents must leave the world they lost: tell them (ABORT).
    fn leave(&mut self, why: Leave, out: &mut Vec<Action>) {
        match why {
            Leave::AtOnce => {
                warn!("the world's host is gone: telling this host's agents to leave")
            }
            Leave::Refused => warn!(
                "the world's host refuses the connection (no world listens there): telling this host's agents to leave"
            ),
            Leave::TooLong => warn!(
                secs = self.rejoin.within().as_secs_f64(),
                "the world's host did not come back within --rejoin-for: telling this host's agents to leave"
            ),
        }
        out.push(Action::Abort);
        self.ended = Some(Instant::now());
    }
}

#[cfg(test)]
#[path = "machine_tests.rs"]
mod tests;
