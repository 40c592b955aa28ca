//! A bridge's side of Zenoh: its session, the mission's keys, and what Zenoh's callbacks hand
//! the bridge thread. A callback reads the key of what came into what it names (a slot, a
//! gatherer and a hunter, whose token) before it hands it over, so that the thread matches on
//! types, never on strings, and pokes the thread awake.

use crate::BridgeError;
use crate::keys::{Keys, Token};
use crate::wake::Poke;
use std::sync::mpsc::{Receiver, Sender, channel};
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::Query;

/// What Zenoh's callbacks hand the bridge thread.
pub(crate) enum Inbound {
    /// A frame on `up/<slot>` (on the world's host), and the slot its key names.
    Up(Option<usize>, Vec<u8>),
    /// A frame on `down` (on the other hosts).
    Down(Vec<u8>),
    /// A request for a gatherer on this host, and the gatherer and the hunter's slot its key
    /// names.
    Request(Option<(u32, usize)>, Query),
    /// The answer (none: the query ended without one) to an outgoing request.
    Reply(u64, Option<Vec<u8>>),
    /// A question for the mission file (world's host only).
    Mission(Query),
    /// A liveliness token came (true) or went.
    Token(Token, bool),
}

/// What a callback holds to hand the bridge thread something and wake it.
#[derive(Clone)]
pub(crate) struct Hand {
    tx: Sender<Inbound>,
    poke: Poke,
}

impl Hand {
    pub(crate) fn give(&self, m: Inbound) {
        let _ = self.tx.send(m);
        self.poke.poke();
    }
}

/// The bridge's session, keys, and the channel its callbacks fill.
pub(crate) struct Net {
    pub(crate) session: zenoh::Session,
    pub(crate) keys: Keys,
    pub(crate) hand: Hand,
    rx: Receiver<Inbound>,
}

/// Most messages a bridge takes from one source before it looks at the others.
pub(crate) const BUDGET: usize = 4096;

impl Net {
    pub(crate) fn new(session: zenoh::Session, keys: Keys, poke: Poke) -> Net {
        let (tx, rx) = channel();
        Net {
            session,
            keys,
            hand: Hand { tx, poke },
            rx,
        }
    }

    /// Take what the callbacks handed over (at most [`BUDGET`]).
    pub(crate) fn inbound(&self) -> Vec<Inbound> {
        self.rx.try_iter().take(BUDGET).collect()
    }

    /// A publisher of this side's ordered stream.
    pub(crate) fn publisher(
        &self,
        key: String,
    ) -> Result<zenoh::pubsub::Publisher<'static>, BridgeError> {
        self.session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            // Sent at once, not held for a batch: a barrier waits for each of these.
            .express(true)
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring a publisher", e))
    }

    /// The other side's ordered stream: `down` (on the other hosts).
    pub(crate) fn subscribe_down(&self) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        self.subscribe(self.keys.down(), |_, bytes| Inbound::Down(bytes))
    }

    /// The other hosts' ordered streams, a key a slot: `up/*` (on the world's host).
    pub(crate) fn subscribe_ups(&self) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        let keys = self.keys.clone();
        self.subscribe(self.keys.ups(), move |key, bytes| {
            Inbound::Up(keys.up_slot(key), bytes)
        })
    }

    /// A subscriber that hands every sample of `key` to the bridge thread, as `read` makes it
    /// of the sample's key and bytes.
    fn subscribe(
        &self,
        key: String,
        read: impl Fn(&str, Vec<u8>) -> Inbound + Send + Sync + 'static,
    ) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        let hand = self.hand.clone();
        self.session
            .declare_subscriber(key)
            .callback(move |s| {
                hand.give(read(s.key_expr().as_str(), s.payload().to_bytes().to_vec()));
            })
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring a subscriber", e))
    }

    /// Watch liveliness tokens under `key` (with those already there).
    pub(crate) fn watch_alive(
        &self,
        key: String,
    ) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        let (hand, keys) = (self.hand.clone(), self.keys.clone());
        self.session
            .liveliness()
            .declare_subscriber(key)
            .history(true)
            .callback(move |s| {
                let came = s.kind() == zenoh::sample::SampleKind::Put;
                hand.give(Inbound::Token(keys.token(s.key_expr().as_str()), came));
            })
            .wait()
            .map_err(|e| BridgeError::zenoh("watching liveliness", e))
    }

    /// A queryable on `key` whose queries `read` hands to the bridge thread.
    pub(crate) fn queryable(
        &self,
        key: String,
        what: &str,
        read: impl Fn(Query) -> Inbound + Send + Sync + 'static,
    ) -> Result<zenoh::query::Queryable<()>, BridgeError> {
        let hand = self.hand.clone();
        self.session
            .declare_queryable(key)
            .callback(move |q| hand.give(read(q)))
            .wait()
            .map_err(|e| BridgeError::zenoh(&format!("declaring {what}"), e))
    }

    /// Gatherer `j`'s queryable (every hunter's requests to it).
    pub(crate) fn gatherer_queryable(
        &self,
        j: u32,
    ) -> Result<zenoh::query::Queryable<()>, BridgeError> {
        let keys = self.keys.clone();
        self.queryable(self.keys.gatherer(j), "a gatherer's queryable", move |q| {
            Inbound::Request(keys.request_of(q.key_expr().as_str()), q)
        })
    }
}

/// Put `frames` on `publisher`, in order.
pub(crate) fn send_frames(
    publisher: &zenoh::pubsub::Publisher<'static>,
    frames: impl IntoIterator<Item = crate::codec::Frame>,
) -> Result<(), BridgeError> {
    for f in frames {
        publisher
            .put(f.to_bytes())
            .wait()
            .map_err(|e| BridgeError::zenoh("sending", e))?;
    }
    Ok(())
}
