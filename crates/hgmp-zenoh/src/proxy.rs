//! What both ends of a bridge do: stand-ins ([`Proxy`]) for the agents that are not on this
//! host, readiness between hosts, and a hunter's requests to a gatherer on another host (a
//! Zenoh query to the gatherer's queryable; the gatherer's host hands it to the gatherer over
//! iceoryx2 request/response and replies with its response).
//!
//! Who may speak for a slot is checked here as the agents check it: a message from this host's
//! shared memory must come from the node its slot joined from (`Core::nodes`), and a message
//! from the network must be of this mission, for a slot that is not on this host.

use crate::BridgeError;
use crate::codec::{Frame, Wire};
use crate::keys::Keys;
use crate::wake::Poke;
use hgmp_ipc::MissionEnv;
use hgmp_ipc::services::{self, Pub, RrClient, RrServer, S, Sub};
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire, ResponseWire};
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, Sender};
use std::time::{Duration, Instant};
use tracing::{debug, warn};
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::{ConsolidationMode, Query};

/// How long a port opened late (the service exists) may take to open.
const LATE_OPEN: Duration = Duration::from_secs(2);

/// Most messages a bridge takes from one source before it looks at the others.
pub const BUDGET: usize = 4096;

/// What Zenoh's callbacks hand the bridge thread.
pub enum Inbound {
    /// A frame of the other side's ordered stream.
    Stream(Vec<u8>),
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
    /// By gatherer index: a client of that (local) gatherer, and a notifier of its event.
    clients: Vec<Option<(RrClient, Notifier<S>)>>,
    /// By hunter index: notifiers of hunters' events.
    bells: Vec<Option<Notifier<S>>>,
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
            let f = services::open_pubsub::<ToWorld>(&node, env, "up", deadline)?;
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
        let listener = services::listener(&node, env, &format!("ev/{slot}"), deadline)?;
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
            *bell = services::notifier(&self.node, env, &format!("ev/{i}"), deadline).ok();
        }
        if let Some(n) = bell {
            let _ = n.notify();
        }
    }

    /// A client of gatherer `j` (of slot `slot`) from this proxy's node, opened when first used.
    fn client(
        &mut self,
        env: &MissionEnv,
        j: u32,
        slot: u32,
    ) -> Result<&(RrClient, Notifier<S>), BridgeError> {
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
            let n = services::notifier(&self.node, env, &format!("ev/{slot}"), deadline)?;
            self.factories.push(Box::new(rr));
            *entry = Some((client, n));
        }
        Ok(entry.as_ref().expect("just opened"))
    }
}

type Active = ActiveRequest<S, RequestWire, (), ResponseWire, ()>;
type Pending = PendingResponse<S, RequestWire, (), ResponseWire, ()>;

/// A local hunter's request to a gatherer elsewhere, waiting for the Zenoh reply.
struct Outgoing {
    active: Active,
    gatherer: usize,
    hunter: u32,
    since: Instant,
}

/// A hunter's request from elsewhere, handed to a local gatherer, waiting for its response.
struct Incoming {
    query: Query,
    pending: Pending,
    since: Instant,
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
    outgoing: BTreeMap<u64, Outgoing>,
    next_request: u64,
    incoming: Vec<Incoming>,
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

    fn is_here(&self, slot: usize) -> bool {
        self.here.get(slot).copied().unwrap_or(false)
    }

    fn slot(&self, id: AgentId) -> Option<usize> {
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

    /// Requests of this host's hunters to gatherers elsewhere: sent as Zenoh queries.
    pub fn serve_proxies(&mut self) -> Result<(), BridgeError> {
        for g in 0..self.proxies.len() {
            let mut taken = 0;
            while taken < BUDGET {
                let Some(server) = self.proxies[g].as_ref().and_then(|p| p.server.as_ref()) else {
                    break;
                };
                let Some(active) = server
                    .receive()
                    .map_err(|e| hgmp_ipc::IpcError::iox("a proxy receiving a request", e))?
                else {
                    break;
                };
                taken += 1;
                let w = *active.payload();
                let node = active.header().node_id().value();
                let sender = w.header.sender as usize;
                let ok = hgmp_ipc::wire::fits(
                    &w.header,
                    self.mission(),
                    hunter_to_gatherer::kind::REQUEST,
                    None,
                ) && self.slot(AgentId::hunter(w.hunter)) == Some(sender)
                    && self.is_here(sender)
                    && node != 0
                    && self.nodes.get(sender) == Some(&node);
                if !ok {
                    self.refused += 1;
                    continue;
                }
                let id = self.next_request;
                self.next_request += 1;
                let (tx, poke) = (self.tx.clone(), self.poke.clone());
                let key = self.keys.gatherer(self.agents[g].index);
                let sent = self
                    .session
                    .get(key)
                    .payload(w.to_bytes())
                    .consolidation(ConsolidationMode::None)
                    .congestion_control(CongestionControl::Block)
                    .timeout(self.deadline)
                    .callback(move |reply| {
                        let bytes = reply.result().ok().map(|s| s.payload().to_bytes().to_vec());
                        let _ = tx.send(Inbound::Reply(id, bytes));
                        poke.poke();
                    })
                    .wait();
                if let Err(e) = sent {
                    // The hunter's own deadline ends the request.
                    warn!("cannot send a request over zenoh: {e}");
                    continue;
                }
                self.outgoing.insert(
                    id,
                    Outgoing {
                        active,
                        gatherer: g,
                        hunter: w.hunter,
                        since: Instant::now(),
                    },
                );
            }
        }
        Ok(())
    }

    /// The answer to outgoing request `id` (a query's end without one is `None`).
    pub fn on_reply(&mut self, id: u64, bytes: Option<Vec<u8>>) {
        let Some(bytes) = bytes else {
            // The query ended. A reply came first (and took the request) or none will.
            return;
        };
        let Some(o) = self.outgoing.remove(&id) else {
            return;
        };
        let w = match ResponseWire::from_bytes(&bytes) {
            Ok(w) => w,
            Err(e) => {
                warn!("refused a response from the network: {e}");
                self.refused += 1;
                return;
            }
        };
        let kind = gatherer_to_hunter::kind::RESPONSE;
        if !hgmp_ipc::wire::fits(&w.header, self.mission(), kind, None)
            || w.header.sender as usize != o.gatherer
            || w.hunter != o.hunter
        {
            self.refused += 1;
            return;
        }
        if let Err(e) = o.active.send_copy(w) {
            debug!("the hunter went away before its response: {e:?}");
        }
        let env = &self.env;
        if let Some(p) = self.proxies[o.gatherer].as_mut() {
            p.ring(env, o.hunter);
        }
    }

    /// A request from a hunter elsewhere for a gatherer here: handed to the gatherer through
    /// the hunter's proxy.
    pub fn on_query(&mut self, query: Query) {
        let gatherer = query
            .key_expr()
            .as_str()
            .rsplit('/')
            .next()
            .and_then(|j| j.parse::<u32>().ok());
        let w = query
            .payload()
            .map(|p| p.to_bytes())
            .ok_or(crate::codec::CodecError::Empty)
            .and_then(|b| RequestWire::from_bytes(&b));
        let (Some(j), Ok(w)) = (gatherer, w) else {
            self.refused += 1;
            return;
        };
        let gs = self.slot(AgentId::gatherer(j));
        let sender = w.header.sender as usize;
        let ok = hgmp_ipc::wire::fits(
            &w.header,
            self.mission(),
            hunter_to_gatherer::kind::REQUEST,
            None,
        ) && gs.is_some_and(|g| self.is_here(g))
            && self.slot(AgentId::hunter(w.hunter)) == Some(sender)
            && !self.is_here(sender);
        let (Some(gs), true) = (gs, ok) else {
            self.refused += 1;
            return;
        };
        let env = &self.env;
        let Some(proxy) = self.proxies.get_mut(sender).and_then(|p| p.as_mut()) else {
            self.refused += 1;
            return;
        };
        let pending = match proxy.client(env, j, gs as u32) {
            Ok((client, notifier)) => {
                let p = client.send_copy(w);
                let _ = notifier.notify();
                p
            }
            Err(e) => {
                warn!(gatherer = j, "cannot reach the gatherer: {e}");
                return;
            }
        };
        match pending {
            Ok(pending) => self.incoming.push(Incoming {
                query,
                pending,
                since: Instant::now(),
            }),
            Err(e) => warn!(gatherer = j, "cannot send a request: {e:?}"),
        }
    }

    /// Reply to the requests whose gatherers answered; forget those too old to matter.
    pub fn poll_incoming(&mut self) {
        let deadline = self.deadline;
        self.incoming.retain(|inc| match inc.pending.receive() {
            Ok(Some(r)) => {
                let bytes = r.payload().to_bytes();
                if let Err(e) = inc.query.reply(inc.query.key_expr().clone(), bytes).wait() {
                    debug!("cannot reply to a request: {e}");
                }
                false
            }
            Ok(None) => inc.since.elapsed() < deadline * 2,
            Err(_) => false,
        });
        self.outgoing
            .retain(|_, o| o.since.elapsed() < deadline * 2);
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
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring a publisher", e))
    }

    /// A subscriber that hands every sample of `key` to the bridge thread.
    pub fn subscribe(&self, key: String) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
        let (tx, poke) = (self.tx.clone(), self.poke.clone());
        self.session
            .declare_subscriber(key)
            .callback(move |s| {
                let _ = tx.send(Inbound::Stream(s.payload().to_bytes().to_vec()));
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
