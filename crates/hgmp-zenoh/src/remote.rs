//! The bridge on a host without the world: a proxy world (the mission file, every service, the
//! world's publishers, node `world`) for this host's agents, and a proxy for every agent
//! elsewhere. The world's frames come down in order and are published here as the world
//! publishes them; what this host's agents tell the world goes up in order.

use crate::codec::Frame;
use crate::proxy::{self, BUDGET, Core, Inbound, Proxy, send_frames};
use crate::reach::{Leave, Rejoin};
use crate::wake::Wake;
use crate::{BridgeArgs, BridgeError};
use hgmp_ipc::bells::{Bell, Door};
use hgmp_ipc::services::{self, Pub, S, Sizes};
use hgmp_ipc::{MissionEnv, MissionFile};
use hgmp_model::messages::{AgentId, Role};
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::convert;
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, Phase, phase};
use iceoryx2::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tracing::{info, warn};
use zenoh::Wait;

/// How long the bridge waits for this host's agents to leave after the mission's end.
const LEAVE: Duration = Duration::from_secs(3);

/// Ask the world's host for the mission file until `timeout`.
pub(crate) fn fetch_mission(
    session: &zenoh::Session,
    key: &str,
    mission: &str,
    timeout: Duration,
) -> Result<MissionFile, BridgeError> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        let replies = session
            .get(key)
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(|e| BridgeError::zenoh("asking for the mission", e))?;
        // Bounded: the query ends after its timeout.
        while let Ok(reply) = replies.recv() {
            let Ok(sample) = reply.result() else { continue };
            let bytes = sample.payload().to_bytes();
            if bytes.len() > hgmp_config::files::CONFIG.bytes as usize * 4 {
                return Err(BridgeError::BadMissionFile("too large".into()));
            }
            let file: MissionFile = serde_json::from_slice(&bytes)
                .map_err(|e| BridgeError::BadMissionFile(e.to_string()))?;
            if file.name != mission {
                return Err(BridgeError::BadMissionFile(format!(
                    "it is of mission {}",
                    file.name
                )));
            }
            return Ok(file);
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(BridgeError::NoWorld(mission.into(), timeout.as_millis()))
}

/// The proxy world's own ports.
struct WorldPorts {
    phase_pub: Pub<Phase>,
    obs_pub: Pub<[ObservationWire]>,
    board_pub: Pub<[BoardItem]>,
    up_sub: services::UpSub,
    /// The bells of this host's agents.
    bells: Vec<Bell>,
}

pub fn run(
    args: &BridgeArgs,
    local: &[AgentId],
    session: zenoh::Session,
    wake: Wake,
    stop: Arc<AtomicBool>,
) -> Result<(), BridgeError> {
    let env = MissionEnv::new(&args.mission)?;
    let keys = crate::keys::Keys::new(&env.name);
    let mut file = fetch_mission(&session, &keys.mission(), &env.name, args.join_timeout)?;
    // This host's agents watch this process as their world.
    let me = hgmp_ipc::liveness::ProcId::me();
    (file.world_pid, file.world_start) = (me.pid, me.start);
    let m = file.mission()?;
    let params = m.params;
    let agents = params.agents();
    for a in local {
        if params.slot_of(*a).is_none() {
            return Err(BridgeError::NotAnAgent(*a, args.mission.clone()));
        }
    }
    let here: Vec<bool> = agents.iter().map(|a| local.contains(a)).collect();
    let _lock = hgmp_ipc::lock::MissionLock::acquire(&hgmp_ipc::env::runtime_root(), &env.name)?;
    env.cleanup();
    std::fs::create_dir_all(&env.dir)
        .map_err(|e| hgmp_ipc::IpcError::io(format!("creating {}", env.dir.display()), e))?;
    let result = (|| {
        let node = services::node(&env, "world")?;
        let count = |r: Role| agents.iter().filter(|a| a.role == r).count();
        let sizes = Sizes {
            agents: agents.len(),
            hunters: count(Role::Hunter),
            gatherers: count(Role::Gatherer),
        };
        let sv = services::create(&node, &env, sizes)?;
        let port = |what: &str, e: &dyn std::fmt::Debug| {
            hgmp_ipc::IpcError::iox(format!("bridge {what}"), e)
        };
        let ports = WorldPorts {
            phase_pub: sv
                .phase
                .publisher_builder()
                .create()
                .map_err(|e| port("phase", &e))?,
            obs_pub: sv
                .obs
                .publisher_builder()
                .initial_max_slice_len(agents.len().max(1) * 2)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| port("obs", &e))?,
            board_pub: sv
                .board
                .publisher_builder()
                .initial_max_slice_len(agents.len() * 2 + 1)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| port("board", &e))?,
            up_sub: services::UpSub::create(&sv.up)?,
            bells: sv
                .agent_events
                .iter()
                .enumerate()
                .filter(|(s, _)| here[*s])
                .map(|(s, f)| {
                    let event = f
                        .notifier_builder()
                        .create()
                        .map_err(|e| port("ev/<slot>", &e))?;
                    Ok(Bell::new(
                        sv.bells.clone(),
                        Door::Slot(s as u32),
                        Some(event),
                    ))
                })
                .collect::<Result<_, hgmp_ipc::IpcError>>()?,
        };
        let world_listener = sv
            .world_event
            .listener_builder()
            .create()
            .map_err(|e| port("ev/world", &e))?;
        // This host's agents ring the world's door: the bridge waits on a `WaitSet`.
        sv.bells.wait_by_event(Door::World);
        let ready_sub = sv
            .ready
            .subscriber_builder()
            .create()
            .map_err(|e| port("ready", &e))?;
        let (tx, rx) = std::sync::mpsc::channel();
        let mut core = Core::new(
            env.clone(),
            params.clone(),
            session.clone(),
            here.clone(),
            ready_sub,
            tx,
            rx,
            wake.poke(),
            Duration::from_millis(m.runtime.phase_deadline_ms),
        );
        let deadline = Instant::now() + args.join_timeout;
        let mut listeners = vec![world_listener];
        for (slot, a) in agents.iter().enumerate() {
            if !here[slot] {
                let (p, l) = Proxy::open(&env, &params, *a, slot as u32, false, deadline)?;
                core.proxies[slot] = Some(p);
                listeners.push(l);
            }
        }
        env.write_mission(&file)?;
        let mut upstream = Upstream {
            pubs: Vec::new(),
            tokens: Vec::new(),
            session: session.clone(),
            keys: crate::keys::Keys::new(&env.name),
            zid: session.zid().to_string(),
            next_look: Instant::now(),
        };
        for (slot, h) in here.iter().enumerate() {
            let p = if *h {
                Some(core.publisher(keys.up(slot))?)
            } else {
                None
            };
            upstream.pubs.push(p);
            upstream.tokens.push(None);
            if *h {
                // A token per agent of this host: the world's host loses the agent when it
                // goes (its process died, or the link is cut and the lease ran out).
                upstream.declare(slot)?;
            }
        }
        let _down = core.subscribe(keys.down())?;
        let _gatherers = core.declare_gatherers()?;
        let host = format!("host/{}", session.zid());
        let _token = session
            .liveliness()
            .declare_token(keys.alive(&host))
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring liveliness", e))?;
        let _world = core.watch_alive(keys.alive("world"))?;
        let ws = WaitSetBuilder::new()
            .signal_handling_mode(iceoryx2::signal_handling_mode::SignalHandlingMode::Disabled)
            .create::<S>()
            .map_err(|e| port("waitset", &e))?;
        let mut guards = vec![
            ws.attach_notification(&wake.rx)
                .map_err(|e| port("waitset", &e))?,
        ];
        for l in &listeners {
            guards.push(ws.attach_notification(l).map_err(|e| port("waitset", &e))?);
        }
        info!(mission = %env.name, local = local.len(), "bridge up: connected to the world's host");
        let endpoints = crate::reach::endpoints(&crate::session::config(&args.zenoh, &args.side)?);
        let mut rejoin = Rejoin::new(args.rejoin_for, endpoints);
        let r = serve(
            &mut core,
            &ports,
            &mut upstream,
            (&ws, &listeners, &wake),
            &stop,
            local,
            &mut rejoin,
        );
        drop(guards);
        if core.refused > 0 {
            warn!(refused = core.refused, "the bridge refused messages");
        }
        r
    })();
    let _ = session.close().wait();
    env.cleanup();
    result
}

/// What the bridge blocks on.
type Waits<'a> = (
    &'a WaitSet<S>,
    &'a [iceoryx2::port::listener::Listener<S>],
    &'a Wake,
);

/// Tell this host's agents that the world ended the mission (they leave).
fn abort(core: &Core, ports: &WorldPorts) {
    let h = Header::new(core.mission(), 0, WORLD, world_to_agent::kind::PHASE);
    publish_phase(
        core,
        ports,
        Phase {
            header: h,
            phase: phase::ABORT,
            items: 0,
        },
    );
}

fn serve(
    core: &mut Core,
    ports: &WorldPorts,
    upstream: &mut Upstream,
    (ws, listeners, wake): Waits<'_>,
    stop: &AtomicBool,
    local: &[AgentId],
    rejoin: &mut Rejoin,
) -> Result<(), BridgeError> {
    let mut ended: Option<Instant> = None;
    let within = rejoin.within();
    let leave = |why: Leave| match why {
        Leave::AtOnce => warn!("the world's host is gone: telling this host's agents to leave"),
        Leave::Refused => warn!(
            "the world's host refuses the connection (no world listens there): telling this host's agents to leave"
        ),
        Leave::TooLong => warn!(
            secs = within.as_secs_f64(),
            "the world's host did not come back within --rejoin-for: telling this host's agents to leave"
        ),
    };
    loop {
        for msg in core.inbound() {
            match msg {
                Inbound::Stream(_, b) => match Frame::from_bytes(&b) {
                    Ok(Frame::Phase(p)) => {
                        if world_frame(core, &p.header) {
                            // The world's own stream: its host is back, whatever its token says.
                            if let Some(out) = rejoin.back(Instant::now()) {
                                info!(
                                    ms = out.as_millis() as u64,
                                    "the world's host is back (its phases come again)"
                                );
                            }
                            publish_phase(core, ports, p);
                            if matches!(p.phase, phase::FINISH | phase::ABORT) && ended.is_none() {
                                ended = Some(Instant::now());
                            }
                        }
                    }
                    Ok(Frame::Obs(mut v)) => {
                        if v.first().is_none_or(|w| world_frame(core, &w.header)) {
                            // Who may speak for each slot here: this host's nodes, not the
                            // world's host's.
                            for (slot, w) in v.iter_mut().take(core.nodes.len()).enumerate() {
                                let here = match &core.proxies[slot] {
                                    Some(p) => p.id(),
                                    None => core.nodes[slot],
                                };
                                w.node = convert::node_to_wire(here);
                            }
                            publish_slice(&ports.obs_pub, &v);
                        }
                    }
                    Ok(Frame::Board(v)) => {
                        if v.first().is_none_or(|w| world_frame(core, &w.header)) {
                            publish_slice(&ports.board_pub, &v);
                        }
                    }
                    Ok(Frame::Ready(w)) => {
                        core.ready_in(w);
                    }
                    Ok(Frame::Up(_)) => core.refused += 1,
                    Err(e) => {
                        warn!("refused a frame from the network: {e}");
                        core.refused += 1;
                    }
                },
                Inbound::Query(q) => core.on_query(q),
                Inbound::Reply(id, b) => core.on_reply(id, b),
                Inbound::Mission(_) => {}
                Inbound::Alive(_, true) => {
                    if let Some(out) = rejoin.back(Instant::now()) {
                        info!(
                            ms = out.as_millis() as u64,
                            "the world's host is back: this host's agents rejoin (the world tells them they were lost)"
                        );
                    }
                }
                Inbound::Alive(_, false) if ended.is_none() => match rejoin.cut(Instant::now()) {
                    Some(why) => {
                        leave(why);
                        abort(core, ports);
                        ended = Some(Instant::now());
                    }
                    None => warn!(
                        secs = within.as_secs_f64(),
                        "the world's host is out of reach (its token went): waiting for it (--rejoin-for)"
                    ),
                },
                Inbound::Alive(_, false) => {}
            }
        }
        if ended.is_none()
            && let Some(why) = rejoin.poll(Instant::now())
        {
            leave(why);
            abort(core, ports);
            ended = Some(Instant::now());
        }
        // What this host's agents tell the world, after the readiness they sent before it.
        let mut ups = Vec::new();
        while ups.len() < BUDGET
            && let Some(s) = ports
                .up_sub
                .receive()
                .map_err(|e| hgmp_ipc::IpcError::iox("receiving on up", e))?
        {
            ups.push((*s.payload(), s.header().node_id().value()));
        }
        let ready = core.ready_out()?;
        upstream.send(ready)?;
        let mut frames = Vec::new();
        for (m, node) in ups {
            if let Some(m) = from_local(core, m, node) {
                frames.push(Frame::Up(Box::new(m)));
            }
        }
        upstream.send(frames)?;
        upstream.look(core);
        core.serve_proxies()?;
        core.poll_incoming();
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        if let Some(t) = ended
            && (agents_gone(core, local) || t.elapsed() > LEAVE)
        {
            return Ok(());
        }
        proxy::wait(ws, listeners, wake, Duration::from_millis(100));
    }
}

/// What this host's agents say to the world's host: their `up` publishers (a key per slot)
/// and their liveliness tokens, by slot.
struct Upstream {
    pubs: Vec<Option<zenoh::pubsub::Publisher<'static>>>,
    /// A token while the agent's node here lives (or it has not joined yet).
    tokens: Vec<Option<zenoh::liveliness::LivelinessToken>>,
    session: zenoh::Session,
    keys: crate::keys::Keys,
    zid: String,
    next_look: Instant,
}

impl Upstream {
    fn declare(&mut self, slot: usize) -> Result<(), BridgeError> {
        let t = self
            .session
            .liveliness()
            .declare_token(self.keys.agent_alive(slot, &self.zid))
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring an agent's liveliness", e))?;
        self.tokens[slot] = Some(t);
        Ok(())
    }

    /// Each frame on the key of the slot it speaks for, in order; an agent that joins again
    /// gets its token back first (the world's host clears the loss before it reads the JOIN).
    fn send(&mut self, frames: Vec<Frame>) -> Result<(), BridgeError> {
        for f in frames {
            let Some(slot) = f
                .sender()
                .filter(|&s| self.pubs.get(s).is_some_and(|p| p.is_some()))
            else {
                continue;
            };
            if let Frame::Up(m) = &f
                && m.header.kind == kind::JOIN
                && self.tokens[slot].is_none()
            {
                self.declare(slot)?;
            }
            if let Some(p) = &self.pubs[slot] {
                send_frames(p, [f])?;
            }
        }
        Ok(())
    }

    /// Every 100 ms: drop the token of an agent whose node here is dead (its process died;
    /// several agents share this bridge under `hgmp bridge`).
    fn look(&mut self, core: &Core) {
        if Instant::now() < self.next_look {
            return;
        }
        self.next_look = Instant::now() + Duration::from_millis(100);
        for slot in 0..self.tokens.len() {
            let node = core.nodes[slot];
            if self.tokens[slot].is_some() && node != 0 && !node_alive(core, node) {
                info!(
                    slot,
                    "an agent of this host is gone: its liveliness token goes"
                );
                self.tokens[slot] = None;
            }
        }
    }
}

/// Whether a frame from the network is the world's, of this mission.
fn world_frame(core: &mut Core, h: &Header) -> bool {
    let ok = h.mission == core.mission()
        && h.sender == WORLD
        && h.version == hgmp_proto::PROTOCOL_VERSION;
    if !ok {
        core.refused += 1;
    }
    ok
}

fn publish_phase(core: &Core, ports: &WorldPorts, p: Phase) {
    if ports.phase_pub.send_copy(p).is_err() {
        warn!("cannot publish a phase");
    }
    let _ = &core.here;
    for b in &ports.bells {
        b.ring();
    }
}

fn publish_slice<T: Copy + std::fmt::Debug + ZeroCopySend>(p: &Pub<[T]>, items: &[T]) {
    match p.loan_slice_uninit(items.len()) {
        Ok(s) => {
            if s.write_from_fn(|i| items[i]).send().is_err() {
                warn!("cannot publish a slice");
            }
        }
        Err(e) => warn!("cannot loan a slice of {}: {e:?}", items.len()),
    }
}

/// A message of an agent on this host to the world, if it comes from the node its slot joined
/// from here (a JOIN binds the slot, unless another live node holds it).
fn from_local(core: &mut Core, m: ToWorld, node: u128) -> Option<ToWorld> {
    let slot = m.header.sender as usize;
    if !core.here.get(slot).copied().unwrap_or(false) || m.header.mission != core.mission() {
        core.refused += 1;
        return None;
    }
    let bound = core.nodes[slot];
    if m.header.kind == kind::JOIN && bound != node {
        if bound == 0 || !node_alive(core, bound) {
            core.nodes[slot] = node;
        } else {
            core.refused += 1;
            return None;
        }
    } else if bound != node {
        core.refused += 1;
        return None;
    }
    Some(m)
}

fn node_alive(core: &Core, id: u128) -> bool {
    let mut alive = false;
    let _ = Node::<S>::list(&core.env.config, |state| {
        if let iceoryx2::node::NodeState::Alive(v) = &state
            && iceoryx2::node::NodeView::id(v).value() == id
        {
            alive = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    alive
}

/// Whether no node of this host's agents is alive any more.
fn agents_gone(core: &Core, local: &[AgentId]) -> bool {
    let names: Vec<String> = local
        .iter()
        .map(|a| format!("{}-{}", a.role.name(), a.index))
        .collect();
    let mut others = 0;
    let _ = Node::<S>::list(&core.env.config, |state| {
        if let iceoryx2::node::NodeState::Alive(v) = &state
            && iceoryx2::node::NodeView::details(v)
                .as_ref()
                .is_some_and(|d| names.iter().any(|n| n == d.name().as_str()))
        {
            others += 1;
        }
        CallbackProgression::Continue
    });
    others == 0
}
