//! What both ends of a bridge hold: the book of who may speak for each slot (`Gate`), the
//! proxies of the agents that are not on this host, the Zenoh side (`Net`), the requests in
//! flight both ways, and readiness and gatherers' peer messages between hosts.

use crate::BridgeError;
use crate::codec::Frame;
use crate::gate::{Gate, PeerRoute, ReadyRoute};
use crate::net::{BUDGET, Net};
use crate::proxy::Proxy;
use crate::requests::Requests;
use hgmp_model::messages::Role;
use hgmp_model::params::{Params, TaskRoute};
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::ReadinessWire;
use hgmp_shm::{MissionEnv, Pub, S, ShmError, Sub};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::{PayloadHeader, ZeroCopySend};
use std::time::{Duration, Instant};
use tracing::warn;

/// The state both ends of a bridge share.
pub(crate) struct Core {
    pub(crate) env: MissionEnv,
    pub(crate) params: Params,
    pub(crate) gate: Gate,
    pub(crate) net: Net,
    /// By slot: the proxies of agents that run elsewhere.
    pub(crate) proxies: Vec<Option<Proxy>>,
    ready_sub: Sub<ReadinessWire>,
    /// This host's `peer` service (a mission whose allocator has gatherer-side messages).
    peer_sub: Option<Sub<[PeerWire]>>,
    requests: Requests,
}

/// A bridge's subscribers to this host's readiness and (a mission with the `peer` service)
/// gatherers' peer messages.
pub(crate) type Subs = (Sub<ReadinessWire>, Option<Sub<[PeerWire]>>);

/// Whether the mission of `params` has the `peer` service (as the world makes it).
pub(crate) fn has_peers(params: &Params) -> bool {
    params.route() == TaskRoute::Claims
}

/// Publish `items` as one slice on `p` (a failure is a warning: the receivers count what they
/// miss, as with any lost sample).
pub(crate) fn publish_slice<T: Copy + std::fmt::Debug + ZeroCopySend>(p: &Pub<[T]>, items: &[T]) {
    match p.loan_slice_uninit(items.len()) {
        Ok(s) => {
            if s.write_from_fn(|i| items[i]).send().is_err() {
                warn!("cannot publish a slice");
            }
        }
        Err(e) => warn!("cannot loan a slice of {}: {e:?}", items.len()),
    }
}

impl Core {
    /// `here` by slot: the agent runs on this host. `deadline`: how long a request may wait
    /// for its answer (the mission's phase deadline).
    pub(crate) fn new(
        env: MissionEnv,
        params: Params,
        net: Net,
        here: Vec<bool>,
        (ready_sub, peer_sub): Subs,
        deadline: Duration,
    ) -> Core {
        let n = params.agents().len();
        Core {
            gate: Gate::new(env.id, params.clone(), here),
            env,
            params,
            net,
            proxies: (0..n).map(|_| None).collect(),
            ready_sub,
            peer_sub,
            requests: Requests::new(deadline),
        }
    }

    pub(crate) fn mission(&self) -> u64 {
        self.gate.mission()
    }

    /// Open a proxy for every slot that is not here (`up`: it also publishes the agent's
    /// messages to the world), each with its listener on `ev/<slot>`.
    pub(crate) fn open_proxies(
        &mut self,
        up: bool,
        deadline: Instant,
    ) -> Result<Vec<Listener<S>>, BridgeError> {
        let mut listeners = Vec::new();
        for (slot, a) in self.params.agents().into_iter().enumerate() {
            if self.gate.is_here(slot) {
                continue;
            }
            let (p, l) = Proxy::open(&self.env, &self.params, a, slot as u32, up, deadline)?;
            self.gate.stand_in(slot, p.id());
            self.proxies[slot] = Some(p);
            listeners.push(l);
        }
        Ok(listeners)
    }

    /// Declare a queryable for every gatherer on this host.
    pub(crate) fn declare_gatherers(
        &self,
    ) -> Result<Vec<zenoh::query::Queryable<()>>, BridgeError> {
        let agents = self.params.agents();
        let here = |(slot, a): &(usize, &hgmp_model::messages::AgentId)| {
            a.role == Role::Gatherer && self.gate.is_here(*slot)
        };
        agents
            .iter()
            .enumerate()
            .filter(here)
            .map(|(_, a)| self.net.gatherer_queryable(a.index))
            .collect()
    }

    /// This host's gatherers' readiness for hunters elsewhere, as frames to send.
    pub(crate) fn ready_out(&mut self) -> Result<Vec<Frame>, BridgeError> {
        let mut out = Vec::new();
        while out.len() < BUDGET
            && let Some(s) = self
                .ready_sub
                .receive()
                .map_err(|e| ShmError::iox("receiving readiness", e))?
        {
            let w = *s.payload();
            if self.gate.ready_from_here(&w, s.header().node_id().value()) {
                out.push(Frame::Ready(w));
            }
        }
        Ok(out)
    }

    /// Readiness from another host: published here by the gatherer's proxy, and its hunter
    /// woken if it is here. True if the hunter is on neither host (the world's host relays it).
    pub(crate) fn ready_in(&mut self, w: ReadinessWire) -> bool {
        let g = match self.gate.ready_route(&w) {
            ReadyRoute::Drop => return false,
            ReadyRoute::Relay => return true,
            ReadyRoute::Here(g) => g,
        };
        let Some(p) = self.proxies[g].as_mut() else {
            return false;
        };
        if let Some(publisher) = &p.ready_pub
            && publisher.send_copy(w).is_err()
        {
            warn!("a proxy could not publish readiness");
        }
        p.ring(&self.env, w.hunter);
        false
    }

    /// This host's gatherers' messages for gatherers elsewhere, as frames to send (each
    /// gatherer publishes them before it tells the world it is done with phase 3: taken after
    /// that word is read, they go out before it).
    pub(crate) fn peers_out(&mut self) -> Result<Vec<Frame>, BridgeError> {
        let mut out = Vec::new();
        let Some(sub) = self.peer_sub.as_ref() else {
            return Ok(out);
        };
        // No budget: every slice published so far must go, or one could fall behind the word
        // it came before (at most a few a gatherer: the service keeps four a connection).
        while let Some(s) = sub
            .receive()
            .map_err(|e| ShmError::iox("receiving peer messages", e))?
        {
            let items = s.payload();
            if self
                .gate
                .peer_from_here(items, s.header().node_id().value())
            {
                out.push(Frame::Peer(items.to_vec()));
            }
        }
        Ok(out)
    }

    /// Peer messages from another host: published here by the sending gatherer's proxy. True
    /// if a receiver is on neither host (the world's host relays them).
    pub(crate) fn peer_in(&mut self, items: &[PeerWire]) -> bool {
        let PeerRoute { here, relay } = self.gate.peer_route(items);
        if let Some(g) = here {
            match self.proxies[g].as_ref().and_then(|p| p.peer_pub.as_ref()) {
                Some(p) => publish_slice(p, items),
                None => warn!(slot = g, "no proxy publishes this gatherer's peer messages"),
            }
        }
        relay
    }

    /// Requests of this host's hunters to gatherers elsewhere: sent as Zenoh queries.
    pub(crate) fn send_requests(&mut self) -> Result<(), BridgeError> {
        self.requests
            .send_out(&self.proxies, &mut self.gate, &self.net)
    }

    /// The answer to outgoing request `id`.
    pub(crate) fn on_reply(&mut self, id: u64, bytes: Option<Vec<u8>>) {
        let (gate, proxies) = (&mut self.gate, &mut self.proxies);
        self.requests.on_reply(id, bytes, gate, proxies, &self.env);
    }

    /// A request from a hunter elsewhere for a gatherer here.
    pub(crate) fn on_query(&mut self, to: Option<(u32, usize)>, q: zenoh::query::Query) {
        let (gate, proxies) = (&mut self.gate, &mut self.proxies);
        self.requests.on_query(to, q, gate, proxies, &self.env);
    }

    /// Reply to the requests whose gatherers answered.
    pub(crate) fn poll_requests(&mut self) {
        self.requests.poll();
    }
}
