//! What both ends of a bridge do: stand-ins ([`Proxy`]) for the agents that are not on this
//! host, and readiness between hosts (a hunter's requests to a gatherer on another host are
//! `requests.rs`).
//!
//! Who may speak for a slot is checked here as the agents check it: a message from this host's
//! shared memory must come from the node its slot joined from (`Core::nodes`), and a message
//! from the network must be of this mission, for a slot that is not on this host.

use crate::BridgeError;
use crate::codec::Frame;
use crate::keys::Keys;
use crate::requests::{Incoming, Outgoing};
use crate::wake::Poke;
use hgmp_ipc::MissionEnv;
use hgmp_ipc::bells::{Bell, Door};
use hgmp_ipc::services::{self, Pub, RrClient, RrServer, S, Sub};
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, Sender};
use std::time::{Duration, Instant};
use tracing::warn;
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::Query;

/// How long a port opened late (the service exists) may take to open.
const LATE_OPEN: Duration = Duration::from_secs(2);

/// Most messages a bridge takes from one source before it looks at the others.
pub const BUDGET: usize = 4096;

/// What Zenoh's callbacks hand the bridge thread.
pub enum Inbound {
    /// A frame of the other side's ordered stream, and its key.
    Stream(String, Vec<u8>),
    /// A request for a gatherer on this host.
    Query(Query),
    /// The answer (none: the query ended without one) to an outgoing request.
    Reply(u64, Option<Vec<u8>>),
    /// A question for the mission file (world's host only).
    Mission(Query),
    /// A liveliness token (its key) came (true) or went.
    Alive(String, bool),
}

/// A stand-in for the agent of one slot, which runs on another host: an iceoryx2 node with the
/// agent's name and the ports through which this host's processes reach it.
pub struct Proxy {
    pub agent: AgentId,
    pub up_pub: Option<Pub<ToWorld>>,
    pub ready_pub: Option<Pub<ReadinessWire>>,
    pub server: Option<RrServer>,
    /// By gatherer index: a client of that (local) gatherer, and its bell.
    clients: Vec<Option<(RrClient, Bell)>>,
    /// By hunter index: hunters' bells.
    bells: Vec<Option<Bell>>,
    factories: Vec<Box<dyn std::any::Any>>,
    pub node: Node<S>,
}

impl Proxy {
    /// The proxy of `agent` (slot `slot`) and its listener on `ev/<slot>`; `up`: also publish
    /// the agent's messages to the world (on the world's host).
    pub fn open(
        env: &MissionEnv,
        params: &Params,
        agent: AgentId,
        slot: u32,
        up: bool,
        deadline: Instant,
    ) -> Result<(Proxy, Listener<S>), BridgeError> {
        let port = |what: &str, e: &dyn std::fmt::Debug| {
            hgmp_ipc::IpcError::iox(format!("proxy of {agent}: {what}"), e)
        };
        let node = services::node(env, &format!("{}-{}", agent.role.name(), agent.index))?;
        let mut factories: Vec<Box<dyn std::any::Any>> = Vec::new();
        let up_pub = if up {
            let f = services::open_up(&node, env, slot, params.agents().len(), deadline)?;
            let p = f.publisher_builder().create().map_err(|e| port("up", &e))?;
            factories.push(Box::new(f));
            Some(p)
        } else {
            None
        };
        let (ready_pub, server) = if agent.role == Role::Gatherer {
            let f = services::open_pubsub::<ReadinessWire>(&node, env, "ready", deadline)?;
            let p = f
                .publisher_builder()
                .create()
                .map_err(|e| port("ready", &e))?;
            factories.push(Box::new(f));
            let rr = services::open_gatherer(&node, env, agent.index, deadline)?;
            let s = rr
                .server_builder()
                .create()
                .map_err(|e| port("server", &e))?;
            factories.push(Box::new(rr));
            (Some(p), Some(s))
        } else {
            (None, None)
        };
        let listener = services::listener(&node, env, Door::Slot(slot), deadline)?;
        Ok((
            Proxy {
                agent,
                up_pub,
                ready_pub,
                server,
                clients: (0..params.gatherers).map(|_| None).collect(),
                bells: (0..params.hunters).map(|_| None).collect(),
                factories,
                node,
            },
            listener,
        ))
    }

    pub fn id(&self) -> u128 {
        self.node.id().value()
    }

    /// Wake hunter `i` (its slot is its index).
    pub fn ring(&mut self, env: &MissionEnv, i: u32) {
        let Some(bell) = self.bells.get_mut(i as usize) else {
            return;
        };
        if bell.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            *bell = services::bell(&self.node, env, Door::Slot(i), deadline).ok();
        }
        if let Some(b) = bell {
            b.ring();
        }
    }

    /// A client of gatherer `j` (of slot `slot`) from this proxy's node, opened when first used.
    pub(crate) fn client(
        &mut self,
        env: &MissionEnv,
        j: u32,
        slot: u32,
    ) -> Result<&(RrClient, Bell), BridgeError> {
        let entry = self
            .clients
            .get_mut(j as usize)
            .ok_or(hgmp_ipc::IpcError::NoGatherer(j))?;
        if entry.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            let rr = services::open_gatherer(&self.node, env, j, deadline)?;
            let client = rr
                .client_builder()
                .create()
                .map_err(|e| hgmp_ipc::IpcError::iox("proxy client", e))?;
            let n = services::bell(&self.node, env, Door::Slot(slot), deadline)?;
            self.factories.push(Box::new(rr));
            *entry = Some((client, n));
        }
        Ok(entry.as_ref().expect("just opened"))
    }
}

/// The state both ends of a bridge share.
pub struct Core {
    pub env: MissionEnv,
    pub params: Params,
    pub agents: Vec<AgentId>,
    pub keys: Keys,
    pub session: zenoh::Session,
    /// By slot: the agent runs on this host.
    pub here: Vec<bool>,
    /// By slot: the proxies of agents that run elsewhere.
    pub proxies: Vec<Option<Proxy>>,
    /// By slot: the node that may speak for it on this host's shared memory (0: none yet).
    pub nodes: Vec<u128>,
    pub tx: Sender<Inbound>,
    pub rx: Receiver<Inbound>,
    pub poke: Poke,
    pub ready_sub: Sub<ReadinessWire>,
    /// How long a request may wait for its answer (the mission's phase deadline).
    pub deadline: Duration,
    /// Messages refused (hostile or stale input), from either side.
    pub refused: u64,
    pub(crate) outgoing: BTreeMap<u64, Outgoing>,
    pub(crate) next_request: u64,
    pub(crate) incoming: Vec<Incoming>,
}

impl Core {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        env: MissionEnv,
        params: Params,
        session: zenoh::Session,
        here: Vec<bool>,
        ready_sub: Sub<ReadinessWire>,
        tx: Sender<Inbound>,
        rx: Receiver<Inbound>,
        poke: Poke,
        deadline: Duration,
    ) -> Core {
        let agents = params.agents();
        let n = agents.len();
        Core {
            keys: Keys::new(&env.name),
            env,
            params,
            agents,
            session,
            here,
            proxies: (0..n).map(|_| None).collect(),
            nodes: vec![0; n],
            tx,
            rx,
            poke,
            ready_sub,
            deadline,
            refused: 0,
            outgoing: BTreeMap::new(),
            next_request: 0,
            incoming: Vec::new(),
        }
    }

    pub fn mission(&self) -> u64 {
        self.env.id
    }

    pub(crate) fn is_here(&self, slot: usize) -> bool {
        self.here.get(slot).copied().unwrap_or(false)
    }

    pub(crate) fn slot(&self, id: AgentId) -> Option<usize> {
        self.params.slot_of(id).map(|s| s as usize)
    }

    /// Declare a queryable for every gatherer on this host.
    pub fn declare_gatherers(&self) -> Result<Vec<zenoh::query::Queryable<()>>, BridgeError> {
        let mut out = Vec::new();
        for (slot, a) in self.agents.iter().enumerate() {
            if a.role != Role::Gatherer || !self.is_here(slot) {
                continue;
            }
            let (tx, poke) = (self.tx.clone(), self.poke.clone());
            let q = self
                .session
                .declare_queryable(self.keys.gatherer(a.index))
                .callback(move |q| {
                    let _ = tx.send(Inbound::Query(q));
                    poke.poke();
                })
                .wait()
                .map_err(|e| BridgeError::zenoh("declaring a gatherer's queryable", e))?;
            out.push(q);
        }
        Ok(out)
    }

    /// This host's gatherers' readiness for hunters elsewhere, as frames to send.
    pub fn ready_out(&mut self) -> Result<Vec<Frame>, BridgeError> {
        let mut out = Vec::new();
        while out.len() < BUDGET
            && let Some(s) = self
                .ready_sub
                .receive()
                .map_err(|e| hgmp_ipc::IpcError::iox("receiving readiness", e))?
        {
            let w = *s.payload();
            let node = s.header().node_id().value();
            let from = self.slot(AgentId::gatherer(w.gatherer));
            let to = self.slot(AgentId::hunter(w.hunter));
            let sender = w.header.sender as usize;
            // Readiness our own proxies published came from elsewhere; a hunter here reads it.
            if !self.is_here(sender) || to.is_none_or(|h| self.is_here(h)) {
                continue;
            }
            if from != Some(sender) || self.nodes.get(sender) != Some(&node) || node == 0 {
                self.refused += 1;
                continue;
            }
            out.push(Frame::Ready(w));
        }
        Ok(out)
    }

    /// Readiness from another host: published here by the gatherer's proxy, and its hunter
    /// woken if it is here. True if the hunter is on neither host (the world's host relays it).
    pub fn ready_in(&mut self, w: ReadinessWire) -> bool {
        let kind = gatherer_to_hunter::kind::READINESS;
        let from = self.slot(AgentId::gatherer(w.gatherer));
        let to = self.slot(AgentId::hunter(w.hunter));
        let ok = hgmp_ipc::wire::fits(&w.header, self.mission(), kind, None)
            && from == Some(w.header.sender as usize);
        let (Some(g), Some(h), true) = (from, to, ok) else {
            self.refused += 1;
            return false;
        };
        if self.is_here(g) {
            // Our own gatherer's, back from the world's host.
            return false;
        }
        if !self.is_here(h) {
            return true;
        }
        let env = &self.env;
        let Some(p) = self.proxies[g].as_mut() else {
            return false;
        };
        if let Some(publisher) = &p.ready_pub
            && publisher.send_copy(w).is_err()
        {
            warn!("a proxy could not publish readiness");
        }
        p.ring(env, w.hunter);
        false
    }

    /// Take what Zenoh's callbacks handed over (at most [`BUDGET`]).
    pub fn inbound(&mut self) -> Vec<Inbound> {
        self.rx.try_iter().take(BUDGET).collect()
    }

    /// A publisher of this side's ordered stream.
    pub fn publisher(&self, key: String) -> Result<zenoh::pubsub::Publisher<'static>, BridgeError> {
        self.session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            // Sent at once, not held for a batch: a barrier waits for each of these.
            .express(true)
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring a publisher", e))
    }

    /// A subscriber that hands every sample of `key` to the bridge thread.
    pub fn subscribe(&self, key: String) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        let (tx, poke) = (self.tx.clone(), self.poke.clone());
        self.session
            .declare_subscriber(key)
            .callback(move |s| {
                let key = s.key_expr().as_str().to_owned();
                let _ = tx.send(Inbound::Stream(key, s.payload().to_bytes().to_vec()));
                poke.poke();
            })
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring a subscriber", e))
    }

    /// Watch liveliness tokens under `key` (with those already there).
    pub fn watch_alive(&self, key: String) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        let (tx, poke) = (self.tx.clone(), self.poke.clone());
        self.session
            .liveliness()
            .declare_subscriber(key)
            .history(true)
            .callback(move |s| {
                let alive = s.kind() == zenoh::sample::SampleKind::Put;
                let _ = tx.send(Inbound::Alive(s.key_expr().as_str().to_owned(), alive));
                poke.poke();
            })
            .wait()
            .map_err(|e| BridgeError::zenoh("watching liveliness", e))
    }
}

/// Put `frames` on `publisher`, in order.
pub fn send_frames(
    publisher: &zenoh::pubsub::Publisher<'static>,
    frames: impl IntoIterator<Item = Frame>,
) -> Result<(), BridgeError> {
    for f in frames {
        publisher
            .put(f.to_bytes())
            .wait()
            .map_err(|e| BridgeError::zenoh("sending", e))?;
    }
    Ok(())
}

/// Block until something may have come: one of `listeners` or the wake-up socket.
pub fn wait(
    ws: &WaitSet<S>,
    listeners: &[Listener<S>],
    wake: &crate::wake::Wake,
    timeout: Duration,
) {
    let _ = ws.wait_and_process_once_with_timeout(|_| CallbackProgression::Stop, timeout);
    for l in listeners {
        // Level-triggered: drain every listener, or the next wait returns at once.
        let _ = l.try_wait(|_| {});
    }
    wake.drain();
}
