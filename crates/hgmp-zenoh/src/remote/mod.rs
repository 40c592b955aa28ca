//! The bridge on a host without the world: a proxy world (the mission file, every service, the
//! world's publishers, node `world`) for this host's agents, and a proxy for every agent
//! elsewhere. The world's frames come down in order and are published here as the world
//! publishes them; what this host's agents tell the world goes up in order. This file holds the
//! ports and the loop; what the bridge decides is `machine.rs`.

mod machine;
mod upstream;

use crate::both::{Core, publish_slice};
use crate::codec::Frame;
use crate::net::{BUDGET, Inbound, Net};
use crate::reach::Rejoin;
use crate::waits::{Waits, with_waits};
use crate::wake::Wake;
use crate::{BridgeArgs, BridgeError};
use hgmp_model::messages::AgentId;
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, Phase, phase};
use hgmp_shm::{Bell, Door, MissionEnv, MissionFile, Pub, S, ShmError, Sizes, UpSub};
use iceoryx2::config::Config;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use machine::{Action, Event, Nodes, Remote};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tracing::{info, warn};
use upstream::Upstream;
use zenoh::Wait;

/// The proxy world's own ports, and the services it made (kept open while they live).
struct World {
    phase_pub: Pub<Phase>,
    obs_pub: Pub<[ObservationWire]>,
    board_pub: Pub<[BoardItem]>,
    up_sub: UpSub,
    /// The `peer` service, made as the world makes it (a mission whose allocator has
    /// gatherer-side messages).
    peers: Option<hgmp_shm::PeerFactory>,
    /// The bells of this host's agents.
    bells: Vec<Bell>,
    services: hgmp_shm::Services,
    _node: Node<S>,
}

impl World {
    /// Every service of the mission, the world's publishers, and the world's listener (this
    /// host's agents ring the world's door: the bridge waits on a `WaitSet`).
    fn create(
        env: &MissionEnv,
        params: &hgmp_model::params::Params,
        here: &[bool],
    ) -> Result<(World, Listener<S>), BridgeError> {
        let agents = &params.agents();
        let node = hgmp_shm::node(env, hgmp_shm::WORLD)?;
        let sv = hgmp_shm::create(&node, env, Sizes::of(agents))?;
        let peers = crate::both::has_peers(params)
            .then(|| hgmp_shm::create_peers(&node, env, Sizes::of(agents)))
            .transpose()?;
        let port = |what: &str, e: &dyn std::fmt::Debug| ShmError::iox(format!("bridge {what}"), e);
        let slices = |n: usize| n.max(1);
        let phase_pub = sv
            .phase
            .publisher_builder()
            .create()
            .map_err(|e| port("phase", &e))?;
        let obs_pub = sv
            .obs
            .publisher_builder()
            .initial_max_slice_len(slices(agents.len()) * 2)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| port("obs", &e))?;
        let board_pub = sv
            .board
            .publisher_builder()
            .initial_max_slice_len(agents.len() * 2 + 1)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| port("board", &e))?;
        let mut bells = Vec::new();
        for (s, f) in sv.agent_events.iter().enumerate().filter(|(s, _)| here[*s]) {
            let event = f
                .notifier_builder()
                .create()
                .map_err(|e| port("ev/<slot>", &e))?;
            bells.push(Bell::new(
                sv.bells.clone(),
                Door::Slot(s as u32),
                Some(event),
            ));
        }
        let listener = sv
            .world_event
            .listener_builder()
            .create()
            .map_err(|e| port("ev/world", &e))?;
        sv.bells.wait_by_event(Door::World);
        let world = World {
            phase_pub,
            obs_pub,
            board_pub,
            up_sub: UpSub::create(&sv.up)?,
            peers,
            bells,
            services: sv,
            _node: node,
        };
        Ok((world, listener))
    }

    /// Publish a phase and wake this host's agents.
    fn phase(&self, p: Phase) {
        if self.phase_pub.send_copy(p).is_err() {
            warn!("cannot publish a phase");
        }
        for b in &self.bells {
            b.ring();
        }
    }

    /// What this host's agents sent the world since the last look (at most [`BUDGET`]), with
    /// the node each came from.
    fn ups(&self) -> Result<Vec<(Box<hgmp_proto::agent_to_world::ToWorld>, u128)>, BridgeError> {
        let mut ups = Vec::new();
        while ups.len() < BUDGET
            && let Some(s) = self
                .up_sub
                .receive()
                .map_err(|e| ShmError::iox("receiving on up", e))?
        {
            ups.push((Box::new(*s.payload()), s.header().node_id().value()));
        }
        Ok(ups)
    }
}

/// This host's iceoryx2 nodes, as the machine asks about them.
struct HereNodes<'a> {
    config: &'a Config,
    local: &'a [AgentId],
}

impl Nodes for HereNodes<'_> {
    fn alive(&self, id: u128) -> bool {
        hgmp_shm::node_alive(self.config, id)
    }

    fn agents_gone(&self) -> bool {
        hgmp_shm::agents_alive(self.config, self.local) == 0
    }
}

/// The mission file from the world's host (its versions checked), asked for until the join
/// timeout.
pub(crate) fn fetch(
    args: &BridgeArgs,
    session: &zenoh::Session,
) -> Result<MissionFile, BridgeError> {
    let env = MissionEnv::new(&args.mission)?;
    let keys = crate::keys::Keys::new(&env.name);
    crate::mission::fetch(session, &keys.mission(), &env.name, args.join_timeout)
}

/// The bridge of this host's agents `local`, for the mission `file` fetched from the world's
/// host.
pub(crate) fn run(
    args: &BridgeArgs,
    local: &[AgentId],
    mut file: MissionFile,
    session: zenoh::Session,
    wake: Wake,
    stop: Arc<AtomicBool>,
) -> Result<(), BridgeError> {
    let env = MissionEnv::new(&args.mission)?;
    let keys = crate::keys::Keys::new(&env.name);
    // This host's agents watch this process as their world.
    let me = hgmp_shm::ProcId::me();
    (file.world_pid, file.world_start) = (me.pid, me.start);
    let params = file.mission()?.params;
    if let Some(a) = local.iter().find(|a| params.slot_of(**a).is_none()) {
        return Err(BridgeError::NotAnAgent(*a, args.mission.clone()));
    }
    let _lock = hgmp_shm::MissionLock::acquire(&hgmp_shm::runtime_root(), &env.name)?;
    env.cleanup();
    std::fs::create_dir_all(&env.dir)
        .map_err(|e| ShmError::io(format!("creating {}", env.dir.display()), e))?;
    let net = Net::new(session.clone(), keys, wake.poke());
    let result = proxy_world(args, local, &env, &file, net, &wake, &stop);
    let _ = session.close().wait();
    env.cleanup();
    result
}

/// The proxy world of `file`'s mission for the agents `local`: its services, ports and
/// declarations, and the loop.
fn proxy_world(
    args: &BridgeArgs,
    local: &[AgentId],
    env: &MissionEnv,
    file: &MissionFile,
    net: Net,
    wake: &Wake,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    let m = file.mission()?;
    let agents = m.params.agents();
    let here: Vec<bool> = agents.iter().map(|a| local.contains(a)).collect();
    let (world, world_listener) = World::create(env, &m.params, &here)?;
    let ready_sub = world
        .services
        .ready
        .subscriber_builder()
        .create()
        .map_err(|e| ShmError::iox("bridge ready", e))?;
    let peer_sub: Option<hgmp_shm::Sub<[PeerWire]>> = world
        .peers
        .as_ref()
        .map(|f| f.subscriber_builder().create())
        .transpose()
        .map_err(|e| ShmError::iox("bridge peer", e))?;
    let deadline = Duration::from_millis(m.runtime.phase_deadline_ms);
    let mut core = Core::new(
        env.clone(),
        m.params,
        net,
        here.clone(),
        (ready_sub, peer_sub),
        deadline,
    );
    let mut listeners = vec![world_listener];
    listeners.extend(core.open_proxies(false, Instant::now() + args.join_timeout)?);
    env.write_mission(file)?;
    let mut upstream = Upstream::new(&core.net, &here)?;
    let keys = core.net.keys.clone();
    let _declared = (core.net.subscribe_down()?, core.declare_gatherers()?);
    let host = format!("host/{}", core.net.session.zid());
    let _token = core
        .net
        .session
        .liveliness()
        .declare_token(keys.alive(&host))
        .wait()
        .map_err(|e| BridgeError::zenoh("declaring liveliness", e))?;
    let _world = core.net.watch_alive(keys.alive("world"))?;
    info!(mission = %env.name, local = local.len(), "bridge up: connected to the world's host");
    let endpoints = crate::reach::endpoints(&crate::session::config(&args.zenoh, &args.side)?);
    let mut remote = Remote::new(&here, Rejoin::new(args.rejoin_for, endpoints));
    let nodes = HereNodes {
        config: &env.config,
        local,
    };
    let mut hands = Hands {
        core: &mut core,
        world: &world,
        upstream: &mut upstream,
    };
    let r = with_waits(wake, &listeners, |waits| {
        serve(&mut hands, &mut remote, &nodes, waits, stop)
    });
    if core.gate.refused > 0 {
        warn!(refused = core.gate.refused, "the bridge refused messages");
    }
    r
}

/// What the loop carries out the machine's actions with.
struct Hands<'a> {
    core: &'a mut Core,
    world: &'a World,
    upstream: &'a mut Upstream,
}

impl Hands<'_> {
    /// Carry out `actions`; true if the bridge's work is done.
    fn act(&mut self, actions: &mut Vec<Action>) -> Result<bool, BridgeError> {
        let mut done = false;
        for a in actions.drain(..) {
            match a {
                Action::Phase(p) => self.world.phase(p),
                Action::Obs(v) => publish_slice(&self.world.obs_pub, &v),
                Action::Board(v) => publish_slice(&self.world.board_pub, &v),
                Action::Ready(w) => {
                    self.core.ready_in(w);
                }
                Action::Peer(v) => {
                    self.core.peer_in(&v);
                }
                Action::Abort => {
                    let h = Header::new(self.core.mission(), 0, WORLD, world_to_agent::kind::PHASE);
                    self.world.phase(Phase {
                        header: h,
                        phase: phase::ABORT,
                        items: 0,
                    });
                }
                Action::Declare(slot) => self.upstream.declare(slot)?,
                Action::Drop(slot) => self.upstream.drop_token(slot),
                Action::Up(slot, f) => self.upstream.send(slot, f)?,
                Action::Finish => done = true,
            }
        }
        Ok(done)
    }
}

/// The loop: what came down from the world's host, then what this host's agents send up, then
/// the requests both ways, until the machine says the work is done.
fn serve(
    hands: &mut Hands<'_>,
    remote: &mut Remote,
    nodes: &dyn Nodes,
    waits: &Waits<'_>,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    let mut out = Vec::new();
    loop {
        for msg in hands.core.net.inbound() {
            let event = match msg {
                Inbound::Down(bytes) => Event::Down(Frame::from_bytes(&bytes)),
                Inbound::Token(crate::keys::Token::World, came) => Event::World(came),
                Inbound::Request(to, q) => {
                    hands.core.on_query(to, q);
                    continue;
                }
                Inbound::Reply(id, b) => {
                    hands.core.on_reply(id, b);
                    continue;
                }
                // Nothing else is declared here: noise.
                Inbound::Token(..) | Inbound::Up(..) | Inbound::Mission(_) => continue,
            };
            remote.on(&mut hands.core.gate, nodes, event, &mut out);
            hands.act(&mut out)?;
        }
        remote.on(
            &mut hands.core.gate,
            nodes,
            Event::Round(Instant::now()),
            &mut out,
        );
        hands.act(&mut out)?;
        // What this host's agents tell the world, after the readiness and peer messages they
        // sent before it.
        let ups = hands.world.ups()?;
        for f in hands.core.ready_out()? {
            if let Frame::Ready(w) = f {
                remote.on(&mut hands.core.gate, nodes, Event::Ready(w), &mut out);
            }
        }
        for f in hands.core.peers_out()? {
            if let Frame::Peer(v) = f {
                remote.on(&mut hands.core.gate, nodes, Event::Peer(v), &mut out);
            }
        }
        for (m, node) in ups {
            remote.on(&mut hands.core.gate, nodes, Event::Local(m, node), &mut out);
        }
        hands.act(&mut out)?;
        hands.core.send_requests()?;
        hands.core.poll_requests();
        let (now, stop) = (Instant::now(), stop.load(Ordering::Relaxed));
        remote.on(
            &mut hands.core.gate,
            nodes,
            Event::Idle { now, stop },
            &mut out,
        );
        if hands.act(&mut out)? {
            return Ok(());
        }
        waits.wait(Duration::from_millis(100));
    }
}
