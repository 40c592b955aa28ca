//! What this host's agents say to the world's host: a Zenoh publisher a slot (its own `up` key,
//! which access control can pin to this host's certificate) and a liveliness token a slot,
//! which the world's host watches to lose the agent when it goes.

use crate::BridgeError;
use crate::codec::Frame;
use crate::net::{Net, send_frames};
use zenoh::Wait;

/// The `up` publishers and the liveliness tokens of this host's agents, by slot.
pub(super) struct Upstream {
    pubs: Vec<Option<zenoh::pubsub::Publisher<'static>>>,
    /// A token while the agent's node here lives (or it has not joined yet).
    tokens: Vec<Option<zenoh::liveliness::LivelinessToken>>,
    session: zenoh::Session,
    keys: crate::keys::Keys,
    zid: String,
}

impl Upstream {
    /// A publisher and a token for each slot `here` (the world's host loses the agent when its
    /// token goes: its process died, or the link is cut and the lease ran out).
    pub(super) fn new(net: &Net, here: &[bool]) -> Result<Upstream, BridgeError> {
        let mut up = Upstream {
            pubs: Vec::new(),
            tokens: here.iter().map(|_| None).collect(),
            session: net.session.clone(),
            keys: net.keys.clone(),
            zid: net.session.zid().to_string(),
        };
        for (slot, &h) in here.iter().enumerate() {
            up.pubs
                .push(h.then(|| net.publisher(net.keys.up(slot))).transpose()?);
            if h {
                up.declare(slot)?;
            }
        }
        Ok(up)
    }

    /// Declare the token of `slot`'s agent.
    pub(super) fn declare(&mut self, slot: usize) -> Result<(), BridgeError> {
        let t = self
            .session
            .liveliness()
            .declare_token(self.keys.agent_alive(slot, &self.zid))
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring an agent's liveliness", e))?;
        self.tokens[slot] = Some(t);
        Ok(())
    }

    /// Drop the token of `slot`'s agent (its node here died).
    pub(super) fn drop_token(&mut self, slot: usize) {
        if let Some(t) = self.tokens.get_mut(slot) {
            *t = None;
        }
    }

    /// Put `f` on the key of `slot` (a slot of this host; any other is skipped).
    pub(super) fn send(&mut self, slot: usize, f: Frame) -> Result<(), BridgeError> {
        match self.pubs.get(slot) {
            Some(Some(p)) => send_frames(p, [f]),
            _ => Ok(()),
        }
    }
}
