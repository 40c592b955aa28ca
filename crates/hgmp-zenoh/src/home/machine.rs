//! What the bridge on the world's host decides, without a port or a network in sight: the
//! frames the other hosts put up, the liveliness tokens of their agents and bridges, the end
//! of the mission and when to let go. The loop (`mod.rs`) hands it each [`Event`] and carries
//! out each [`Action`].

use crate::codec::{CodecError, Frame};
use crate::gate::Gate;
use crate::keys::Token;
use hgmp_model::messages::AgentId;
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::ReadinessWire;
use hgmp_proto::world_to_agent::phase;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// How long the bridge waits, after the mission's end, for the other hosts to let go.
pub(super) const LINGER: Duration = Duration::from_secs(3);

/// What happened.
#[derive(Debug)]
pub(super) enum Event {
    /// A frame on `up/<slot>`: the slot its key names, and the frame (or why its bytes are
    /// none).
    Up(Option<usize>, Result<Frame, CodecError>),
    /// A liveliness token came (true) or went.
    Token(Token, bool),
    /// The world published this phase (it went down to the other hosts).
    Phase(u32),
    /// A round of the loop is over: whether the bridge was asked to stop.
    Idle { now: Instant, stop: bool },
}

/// What to do about it.
#[derive(Debug, PartialEq)]
pub(super) enum Action {
    /// Publish this on `up` as the agent of its slot (by its proxy), and ring the world.
    ToWorld(Box<ToWorld>),
    /// Readiness from another host: to its hunter here, or on down to the other hosts.
    Ready(ReadinessWire),
    /// A gatherer's peer messages from another host: to the gatherers here, or on down.
    Peer(Vec<PeerWire>),
    /// Tell the world the agent of `slot` is gone (and ring it), or back.
    Away { slot: usize, gone: bool },
    /// The bridge's work is done.
    Finish,
}

/// The world's host's bridge, between its events.
#[derive(Debug)]
pub(super) struct Home {
    /// By slot: tokens alive of a remote agent (None: a slot of this host).
    tokens: Vec<Option<u32>>,
    /// Bridges of other hosts up.
    hosts: usize,
    /// When the world ended the mission.
    ended: Option<Instant>,
}

impl Home {
    /// The bridge standing in for the agents `remote` of the mission `params`.
    pub(super) fn new(params: &Params, remote: &[AgentId]) -> Home {
        let mut tokens = vec![None; params.agents().len()];
        for s in remote.iter().filter_map(|a| params.slot_of(*a)) {
            tokens[s as usize] = Some(0);
        }
        Home {
            tokens,
            hosts: 0,
            ended: None,
        }
    }

    /// What to do about `event` (the gate counts what is refused).
    pub(super) fn on(&mut self, gate: &mut Gate, event: Event) -> Option<Action> {
        match event {
            Event::Up(slot, frame) => up(gate, slot, frame),
            Event::Token(Token::Agent(slot), came) => self.agent_token(slot, came),
            Event::Token(Token::Host, came) => {
                self.hosts = if came {
                    self.hosts + 1
                } else {
                    self.hosts.saturating_sub(1)
                };
                None
            }
            Event::Token(Token::World | Token::Stray, _) => {
                gate.refuse();
                None
            }
            Event::Phase(p) => {
                if matches!(p, phase::FINISH | phase::ABORT) && self.ended.is_none() {
                    info!("the mission ended: the bridge lets the other hosts go");
                    self.ended = Some(Instant::now());
                }
                None
            }
            Event::Idle { now, stop } => self.done(now, stop).then_some(Action::Finish),
        }
    }

    /// A token of `slot` came or went: the slot is gone from when its last token went until
    /// one comes again.
    fn agent_token(&mut self, slot: usize, came: bool) -> Option<Action> {
        // Not a slot of another host: a token for a local agent is noise.
        let n = self.tokens.get_mut(slot)?.as_mut()?;
        if came {
            *n += 1;
            return Some(Action::Away { slot, gone: false });
        }
        *n = n.saturating_sub(1);
        if *n > 0 {
            return None;
        }
        info!(
            slot,
            "a remote agent's liveliness token went: the world loses it"
        );
        Some(Action::Away { slot, gone: true })
    }

    /// Whether to let go: asked to, or the mission is over and the other hosts' bridges went
    /// (their agents left), or they were given long enough. The world waits for the proxies
    /// (named as the agents) to go too.
    fn done(&self, now: Instant, stop: bool) -> bool {
        stop || self
            .ended
            .is_some_and(|t| self.hosts == 0 || now.saturating_duration_since(t) > LINGER)
    }
}

/// A frame from another host on the key of `slot`.
fn up(gate: &mut Gate, slot: Option<usize>, frame: Result<Frame, CodecError>) -> Option<Action> {
    match frame {
        // Each slot's frames on its own key: a host may speak only for the slots whose keys it
        // may put on (Zenoh's access control).
        Ok(f) if slot != f.sender() => {
            warn!(?slot, "refused a frame that speaks for another slot");
        }
        Ok(Frame::Up(mut m)) if gate.stands_in(m.header.sender as usize) => {
            if m.header.kind == kind::JOIN {
                // Its process is on another host: nothing here to watch (the world skips pid 0).
                m.pid_or_phase = 0;
            }
            return Some(Action::ToWorld(m));
        }
        Ok(Frame::Ready(w)) => return Some(Action::Ready(w)),
        Ok(Frame::Peer(v))
            if v.first()
                .is_some_and(|w| gate.stands_in(w.header.sender as usize)) =>
        {
            return Some(Action::Peer(v));
        }
        Ok(_) => {}
        Err(e) => warn!("refused a frame from the network: {e}"),
    }
    gate.refuse();
    None
}

#[cfg(test)]
#[path = "machine_tests.rs"]
mod tests;
