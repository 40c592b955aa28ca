//! Stand-ins ([`Proxy`]) for the agents that are not on this host: an iceoryx2 node of the
//! agent's own name with the ports through which this host's processes reach the agent.

use crate::BridgeError;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::ReadinessWire;
use hgmp_shm::{Bell, Door, MissionEnv, Pub, RrClient, RrServer, S, ShmError};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// How long a port opened late (the service exists) may take to open.
const LATE_OPEN: Duration = Duration::from_secs(2);

/// A stand-in for the agent of one slot, which runs on another host: an iceoryx2 node with the
/// agent's name and the ports through which this host's processes reach it.
pub(crate) struct Proxy {
    pub(crate) agent: AgentId,
    pub(crate) up_pub: Option<Pub<ToWorld>>,
    pub(crate) ready_pub: Option<Pub<ReadinessWire>>,
    pub(crate) server: Option<RrServer>,
    /// A gatherer's messages to the other gatherers (a mission with the `peer` service).
    pub(crate) peer_pub: Option<Pub<[PeerWire]>>,
    /// By gatherer index: a client of that (local) gatherer, and its bell.
    clients: Vec<Option<(RrClient, Bell)>>,
    /// By hunter index: hunters' bells.
    bells: Vec<Option<Bell>>,
    factories: Vec<Box<dyn std::any::Any>>,
    node: Node<S>,
}

impl Proxy {
    /// The proxy of `agent` (slot `slot`) and its listener on `ev/<slot>`; `up`: also publish
    /// the agent's messages to the world (on the world's host).
    pub(crate) fn open(
        env: &MissionEnv,
        params: &Params,
        agent: AgentId,
        slot: u32,
        up: bool,
        deadline: Instant,
    ) -> Result<(Proxy, Listener<S>), BridgeError> {
        let port = |what: &str, e: &dyn std::fmt::Debug| {
            ShmError::iox(format!("proxy of {agent}: {what}"), e)
        };
        let node = hgmp_shm::node(env, &hgmp_shm::agent_node_name(agent))?;
        let mut factories: Vec<Box<dyn std::any::Any>> = Vec::new();
        let up_pub = if up {
            let f = hgmp_shm::open_up(&node, env, slot, params.agents().len(), deadline)?;
            let p = f.publisher_builder().create().map_err(|e| port("up", &e))?;
            factories.push(Box::new(f));
            Some(p)
        } else {
            None
        };
        let (ready_pub, server) = if agent.role == Role::Gatherer {
            let f = hgmp_shm::open_pubsub::<ReadinessWire>(&node, env, "ready", deadline)?;
            let p = f
                .publisher_builder()
                .create()
                .map_err(|e| port("ready", &e))?;
            factories.push(Box::new(f));
            let rr = hgmp_shm::open_gatherer(&node, env, agent.index, deadline)?;
            let s = rr
                .server_builder()
                .create()
                .map_err(|e| port("server", &e))?;
            factories.push(Box::new(rr));
            (Some(p), Some(s))
        } else {
            (None, None)
        };
        let peer_pub = if agent.role == Role::Gatherer && crate::both::has_peers(params) {
            let f = hgmp_shm::open_slices::<PeerWire>(&node, env, "peer", deadline)?;
            let p = f
                .publisher_builder()
                .initial_max_slice_len(hgmp_model::limits::MAX_PEER_ENTRIES)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| port("peer", &e))?;
            factories.push(Box::new(f));
            Some(p)
        } else {
            None
        };
        let listener = hgmp_shm::listener(&node, env, Door::Slot(slot), deadline)?;
        Ok((
            Proxy {
                agent,
                up_pub,
                ready_pub,
                server,
                peer_pub,
                clients: (0..params.gatherers).map(|_| None).collect(),
                bells: (0..params.hunters).map(|_| None).collect(),
                factories,
                node,
            },
            listener,
        ))
    }

    pub(crate) fn id(&self) -> u128 {
        self.node.id().value()
    }

    /// Wake hunter `i` (its slot is its index).
    pub(crate) fn ring(&mut self, env: &MissionEnv, i: u32) {
        let Some(bell) = self.bells.get_mut(i as usize) else {
            return;
        };
        if bell.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            *bell = hgmp_shm::bell(&self.node, env, Door::Slot(i), deadline).ok();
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
            .ok_or(BridgeError::NoGatherer(j))?;
        if entry.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            let rr = hgmp_shm::open_gatherer(&self.node, env, j, deadline)?;
            let client = rr
                .client_builder()
                .create()
                .map_err(|e| ShmError::iox("proxy client", e))?;
            let n = hgmp_shm::bell(&self.node, env, Door::Slot(slot), deadline)?;
            self.factories.push(Box::new(rr));
            *entry = Some((client, n));
        }
        Ok(entry.as_ref().expect("just opened"))
    }
}
