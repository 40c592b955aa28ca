//! An agent's ports: those every agent opens when it joins (phase, obs, board, up, its own
//! door, the world's bell), a hunter's readiness subscriber and its links to gatherers (opened
//! the first time it negotiates with each), a gatherer's readiness publisher, request server
//! and bells of hunters.

use crate::error::IpcError;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::ReadinessWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase};
use hgmp_shm::{Bell, Door, MissionEnv, ProcId, Pub, RrClient, RrServer, S, Sub, Waiter};
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// How long a port opened late (the service exists) may take to open.
const LATE_OPEN: Duration = Duration::from_secs(2);

/// What a process needs to open ports later.
pub(super) struct Opener {
    pub(crate) env: MissionEnv,
    pub(crate) params: Params,
}

/// The mission's nodes and their pids as iceoryx2 lists them, shared by a hunter's links:
/// listed when a link first needs a pid (a reply is slow) and again on a miss, since a listing
/// reads every node's files.
pub(crate) struct PidBook {
    config: iceoryx2::config::Config,
    pids: std::sync::Mutex<Vec<(u128, u32)>>,
}

impl PidBook {
    fn pid_of(&self, node: u128) -> Option<u32> {
        let mut pids = self.pids.lock().unwrap_or_else(|e| e.into_inner());
        let find = |p: &[(u128, u32)]| p.binary_search_by_key(&node, |e| e.0).ok().map(|i| p[i].1);
        find(&pids).or_else(|| {
            *pids = hgmp_shm::node_pids(&self.config);
            find(&pids)
        })
    }
}

/// A hunter's ports to one gatherer: its request/response client and its bell, and the
/// gatherer's process, so that a hunter waiting for a reply stops when that process is gone.
pub struct GathererLink {
    pub(crate) client: RrClient,
    pub(crate) bell: Bell,
    /// The node the gatherer joined from (0: unknown), as the world last said.
    node: u128,
    /// That node's process, once looked up (none: not found, as for a gatherer on another
    /// host, whose node here is its bridge's).
    watched: std::cell::Cell<Option<(u128, Option<ProcId>)>>,
    book: Option<std::sync::Arc<PidBook>>,
    _service: Option<hgmp_shm::Rr>,
}

impl GathererLink {
    /// A link over ports opened elsewhere (the caller keeps their services).
    pub fn new(client: RrClient, bell: Bell) -> Self {
        GathererLink {
            client,
            bell,
            node: 0,
            watched: std::cell::Cell::new(None),
            book: None,
            _service: None,
        }
    }

    /// The gatherer joined from `node` (0: unknown): its process is looked up when first
    /// needed ([`GathererLink::gone`]).
    pub(crate) fn watch(&mut self, node: u128) {
        self.node = node;
    }

    /// Whether the gatherer's process is known to be gone (the kernel says so). The first look
    /// at a node finds its process in the hunter's [`PidBook`].
    pub fn gone(&self) -> bool {
        let (node, Some(book)) = (self.node, &self.book) else {
            return false;
        };
        if node == 0 {
            return false;
        }
        let watched = match self.watched.get() {
            Some(w) if w.0 == node => w,
            _ => {
                let proc = book.pid_of(node).map(|pid| {
                    // Listed, but its process gone already: a pid no live process has.
                    ProcId::of(pid).unwrap_or(ProcId {
                        pid,
                        start: u64::MAX,
                    })
                });
                self.watched.set(Some((node, proc)));
                (node, proc)
            }
        };
        matches!(watched.1, Some(p) if !p.alive())
    }

    /// Send `w` as it is and wake the gatherer, without waiting for an answer (a benchmark's
    /// or a test's message that no hunter would send).
    #[doc(hidden)]
    pub fn send_raw(&self, w: hgmp_proto::hunter_to_gatherer::RequestWire) -> bool {
        let sent = self.client.send_copy(w).is_ok();
        self.bell.ring();
        sent
    }
}

/// The ports of a hunter that talks to gatherers. Links to gatherers are opened the first time
/// the hunter negotiates with each: most hunters talk to few gatherers, and opening every pair
/// at start-up grows with hunters x gatherers (a minute for 192 agents).
pub(super) struct HunterPorts {
    pub(crate) ready_sub: Sub<ReadinessWire>,
    links: Vec<Option<GathererLink>>,
    /// The mission's nodes' pids, for all of this hunter's links (made with the first link).
    book: Option<std::sync::Arc<PidBook>>,
}

impl HunterPorts {
    /// [`HunterPorts::link`], its gatherer's process watched from `joined_from` (the node the
    /// gatherer joined from, as the world said).
    pub(crate) fn watched_link(
        &mut self,
        node: &Node<S>,
        o: &Opener,
        j: u32,
        joined_from: u128,
    ) -> Result<&mut GathererLink, IpcError> {
        let link = self.link(node, o, j)?;
        link.watch(joined_from);
        Ok(link)
    }

    pub(crate) fn link(
        &mut self,
        node: &Node<S>,
        o: &Opener,
        j: u32,
    ) -> Result<&mut GathererLink, IpcError> {
        let slot = self
            .links
            .get_mut(j as usize)
            .ok_or(IpcError::NoGatherer(j))?;
        if slot.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            let rr = hgmp_shm::open_gatherer(node, &o.env, j, deadline)?;
            let client = hgmp_shm::port_or_clean(node, &rr, |f| f.client_builder().create())
                .map_err(|e| IpcError::iox("client", e))?;
            let gs = o
                .params
                .slot_of(AgentId::gatherer(j))
                .expect("a gatherer of the mission");
            let bell = hgmp_shm::bell(node, &o.env, Door::Slot(gs), deadline)?;
            let book = self.book.get_or_insert_with(|| {
                std::sync::Arc::new(PidBook {
                    config: o.env.config.clone(),
                    pids: std::sync::Mutex::new(Vec::new()),
                })
            });
            *slot = Some(GathererLink {
                client,
                bell,
                node: 0,
                watched: std::cell::Cell::new(None),
                book: Some(book.clone()),
                _service: Some(rr),
            });
        }
        Ok(slot.as_mut().expect("just opened"))
    }
}

/// Bells of hunters, by hunter index, opened when first needed.
pub(super) struct HunterBells(Vec<Option<Bell>>);

impl HunterBells {
    /// Wake hunter `i` (a hunter's slot is its index).
    pub(crate) fn ring(&mut self, node: &Node<S>, o: &Opener, i: u32) {
        let Some(slot) = self.0.get_mut(i as usize) else {
            return;
        };
        if slot.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            *slot = hgmp_shm::bell(node, &o.env, Door::Slot(i), deadline).ok();
        }
        if let Some(b) = slot {
            b.ring();
        }
    }
}

/// The ports of a gatherer.
pub(super) struct GathererPorts {
    pub(crate) ready_pub: Pub<ReadinessWire>,
    /// The `peer` service's ports (a gatherer-side allocator's messages), if it has one.
    pub(crate) peer_pub: Option<Pub<[PeerWire]>>,
    pub(crate) peer_sub: Option<Sub<[PeerWire]>>,
    pub(crate) server: RrServer,
    pub(crate) hunters: HunterBells,
}

/// Every port of one agent, and the services they came from (kept open while they live).
pub(super) struct Ports {
    pub(crate) phase_sub: Sub<Phase>,
    pub(crate) obs_sub: Sub<[ObservationWire]>,
    pub(crate) board_sub: Sub<[BoardItem]>,
    pub(crate) up_pub: Pub<ToWorld>,
    pub(crate) world_bell: Bell,
    /// This agent's door: the world and its peers ring it.
    pub(crate) waiter: Waiter,
    pub(crate) hunter: Option<HunterPorts>,
    pub(crate) gatherer: Option<GathererPorts>,
    _factories: Vec<Box<dyn std::any::Any>>,
}

impl Ports {
    /// Open the world's services (waiting for them until `deadline`) and create `me`'s ports.
    pub(crate) fn open(
        node: &Node<S>,
        env: &MissionEnv,
        params: &Params,
        me: AgentId,
        slot: u32,
        deadline: Instant,
    ) -> Result<Self, IpcError> {
        let port =
            |what: &str, e: &dyn std::fmt::Debug| IpcError::iox(format!("{me} port {what}"), e);
        let phase = hgmp_shm::open_pubsub::<Phase>(node, env, "phase", deadline)?;
        let obs = hgmp_shm::open_slices::<ObservationWire>(node, env, "obs", deadline)?;
        let board = hgmp_shm::open_slices::<BoardItem>(node, env, "board", deadline)?;
        let up = hgmp_shm::open_up(node, env, slot, params.agents().len(), deadline)?;
        let phase_sub = hgmp_shm::port_or_clean(node, &phase, |f| f.subscriber_builder().create())
            .map_err(|e| port("phase", &e))?;
        let obs_sub = hgmp_shm::port_or_clean(node, &obs, |f| f.subscriber_builder().create())
            .map_err(|e| port("obs", &e))?;
        let board_sub = hgmp_shm::port_or_clean(node, &board, |f| f.subscriber_builder().create())
            .map_err(|e| port("board", &e))?;
        let up_pub = hgmp_shm::port_or_clean(node, &up, |f| f.publisher_builder().create())
            .map_err(|e| port("up", &e))?;
        let world_bell = hgmp_shm::bell(node, env, Door::World, deadline)?;
        let waiter = hgmp_shm::Bells::open(env, deadline)?.waiter(Door::Slot(slot));
        let mut factories: Vec<Box<dyn std::any::Any>> = vec![
            Box::new(phase),
            Box::new(obs),
            Box::new(board),
            Box::new(up),
        ];
        let agents = params.agents();
        let count = |role| agents.iter().filter(|a| a.role == role).count();
        let mut hunter = None;
        let mut gatherer = None;
        match me.role {
            Role::Hunter => {
                let ready = hgmp_shm::open_pubsub::<ReadinessWire>(node, env, "ready", deadline)?;
                let ready_sub =
                    hgmp_shm::port_or_clean(node, &ready, |f| f.subscriber_builder().create())
                        .map_err(|e| port("ready", &e))?;
                factories.push(Box::new(ready));
                hunter = Some(HunterPorts {
                    ready_sub,
                    links: (0..count(Role::Gatherer)).map(|_| None).collect(),
                    book: None,
                });
            }
            Role::Gatherer => {
                let hunters = count(Role::Hunter);
                gatherer = Some(gatherer_ports(
                    node,
                    env,
                    params,
                    me,
                    hunters,
                    deadline,
                    &mut factories,
                )?);
            }
            Role::Generalist => {}
        }
        Ok(Ports {
            phase_sub,
            obs_sub,
            board_sub,
            up_pub,
            world_bell,
            waiter,
            hunter,
            gatherer,
            _factories: factories,
        })
    }
}

/// A gatherer's own ports: readiness out, its request server (one per slot: a second process
/// of the slot is refused by name), and the peer service for the allocators whose gatherers
/// talk among themselves. Their services go to `factories`, kept as long as the ports.
fn gatherer_ports(
    node: &Node<S>,
    env: &MissionEnv,
    params: &Params,
    me: AgentId,
    hunters: usize,
    deadline: Instant,
    factories: &mut Vec<Box<dyn std::any::Any>>,
) -> Result<GathererPorts, IpcError> {
    let port = |what: &str, e: &dyn std::fmt::Debug| IpcError::iox(format!("{me} port {what}"), e);
    let ready = hgmp_shm::open_pubsub::<ReadinessWire>(node, env, "ready", deadline)?;
    let ready_pub = hgmp_shm::port_or_clean(node, &ready, |f| f.publisher_builder().create())
        .map_err(|e| port("ready", &e))?;
    factories.push(Box::new(ready));
    let rr = hgmp_shm::open_gatherer(node, env, me.index, deadline)?;
    let server = hgmp_shm::port_or_clean(node, &rr, |f| f.server_builder().create())
            .map_err(|e| match e {
                // The gatherer's one server is another process's.
                iceoryx2::service::port_factory::server::ServerCreateError::ExceedsMaxSupportedServers => {
                    IpcError::SlotTaken {
                        agent: me,
                        mission: env.name.clone(),
                        pid: hgmp_shm::pid_of_named(
                            &env.config,
                            &hgmp_shm::agent_node_name(me),
                            node.id().value(),
                        ),
                    }
                }
                e => port("server", &e),
            })?;
    factories.push(Box::new(rr));
    let (mut peer_pub, mut peer_sub) = (None, None);
    if params.route() == hgmp_model::params::TaskRoute::Claims {
        let peer = hgmp_shm::open_slices::<PeerWire>(node, env, "peer", deadline)?;
        peer_pub = Some(
            hgmp_shm::port_or_clean(node, &peer, |f| {
                f.publisher_builder()
                    .initial_max_slice_len(hgmp_model::limits::MAX_PEER_ENTRIES)
                    .allocation_strategy(AllocationStrategy::PowerOfTwo)
                    .create()
            })
            .map_err(|e| port("peer", &e))?,
        );
        peer_sub = Some(
            hgmp_shm::port_or_clean(node, &peer, |f| f.subscriber_builder().create())
                .map_err(|e| port("peer", &e))?,
        );
        factories.push(Box::new(peer));
    }
    Ok(GathererPorts {
        ready_pub,
        peer_pub,
        peer_sub,
        server,
        hunters: HunterBells((0..hunters).map(|_| None).collect()),
    })
}
