//! The bridge on the world's host: a proxy for every agent that joins from elsewhere, and the
//! world's phases, observations, board and this host's readiness sent down to the other hosts.
//! This file holds the ports and the loop; what the bridge decides is `machine.rs`.

mod machine;

use crate::both::Core;
use crate::codec::Frame;
use crate::handshake::{OtherBuilds, USE_ONE_BUILD};
use crate::keys::Keys;
use crate::net::{BUDGET, Inbound, Net, send_frames};
use crate::waits::{Waits, with_waits};
use crate::wake::Wake;
use crate::{BridgeArgs, BridgeError};
use hgmp_model::messages::AgentId;
use hgmp_model::params::Params;
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::ReadinessWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase};
use hgmp_shm::{Away, Bell, Bells, Door, MissionEnv, S, ShmError, Sub};
use iceoryx2::prelude::*;
use machine::{Action, Event, Home};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tracing::{info, warn};
use zenoh::Wait;

/// The world's ports the bridge reads, and the world's bell.
struct World {
    phase: Sub<Phase>,
    obs: Sub<[ObservationWire]>,
    board: Sub<[BoardItem]>,
    bell: Bell,
    /// The services the ports came from (kept open while they live).
    _services: Vec<Box<dyn std::any::Any>>,
    _node: Node<S>,
}

impl World {
    /// The world's ports, and subscribers to this host's readiness and gatherers' peer
    /// messages (for `Core`).
    fn open(
        env: &MissionEnv,
        params: &Params,
        deadline: Instant,
    ) -> Result<(World, crate::both::Subs), BridgeError> {
        let node = hgmp_shm::node(env, "zenoh-bridge")?;
        let port = |what: &str, e: &dyn std::fmt::Debug| ShmError::iox(format!("bridge {what}"), e);
        let phase = hgmp_shm::open_pubsub::<Phase>(&node, env, "phase", deadline)?;
        let obs = hgmp_shm::open_slices::<ObservationWire>(&node, env, "obs", deadline)?;
        let board = hgmp_shm::open_slices::<BoardItem>(&node, env, "board", deadline)?;
        let ready = hgmp_shm::open_pubsub::<ReadinessWire>(&node, env, "ready", deadline)?;
        let ready_sub = ready
            .subscriber_builder()
            .create()
            .map_err(|e| port("ready", &e))?;
        let mut world = World {
            phase: phase
                .subscriber_builder()
                .create()
                .map_err(|e| port("phase", &e))?,
            obs: obs
                .subscriber_builder()
                .create()
                .map_err(|e| port("obs", &e))?,
            board: board
                .subscriber_builder()
                .create()
                .map_err(|e| port("board", &e))?,
            bell: hgmp_shm::bell(&node, env, Door::World, deadline)?,
            _services: vec![
                Box::new(phase),
                Box::new(obs),
                Box::new(board),
                Box::new(ready),
            ],
            _node: node,
        };
        let peer_sub = if crate::both::has_peers(params) {
            let peer = hgmp_shm::open_slices::<PeerWire>(&world._node, env, "peer", deadline)?;
            let sub = peer
                .subscriber_builder()
                .create()
                .map_err(|e| port("peer", &e))?;
            world._services.push(Box::new(peer));
            Some(sub)
        } else {
            None
        };
        Ok((world, (ready_sub, peer_sub)))
    }

    /// What the world published since the last look, down to the other hosts in the order
    /// that keeps causality: the phases are taken first and sent last, after the readiness,
    /// gatherers' peer messages, observations and board they are the signal for. The phases
    /// sent.
    fn forward(
        &self,
        core: &mut Core,
        down: &zenoh::pubsub::Publisher<'static>,
    ) -> Result<Vec<Phase>, BridgeError> {
        let bad = |what: &str, e: &dyn std::fmt::Debug| ShmError::iox(what, e);
        let mut phases = Vec::new();
        while phases.len() < BUDGET
            && let Some(s) = self
                .phase
                .receive()
                .map_err(|e| bad("receiving a phase", &e))?
        {
            phases.push(*s.payload());
        }
        let ready = core.ready_out()?;
        send_frames(down, ready)?;
        // This host's gatherers' messages of phase 3, before the phase that follows it.
        let peers = core.peers_out()?;
        send_frames(down, peers)?;
        while let Some(s) = self.obs.receive().map_err(|e| bad("receiving obs", &e))? {
            core.gate.note_nodes(s.payload());
            send_frames(down, [Frame::Obs(s.payload().to_vec())])?;
        }
        while let Some(s) = self
            .board
            .receive()
            .map_err(|e| bad("receiving the board", &e))?
        {
            send_frames(down, [Frame::Board(s.payload().to_vec())])?;
        }
        send_frames(down, phases.iter().copied().map(Frame::Phase))?;
        Ok(phases)
    }
}

/// What the loop carries out the machine's actions with.
struct Hands {
    core: Core,
    world: World,
    away: Away,
    down: zenoh::pubsub::Publisher<'static>,
}

impl Hands {
    /// Carry out `action`; true if the bridge's work is done.
    fn act(&mut self, action: Action) -> Result<bool, BridgeError> {
        match action {
            Action::ToWorld(m) => {
                let p = self.core.proxies[m.header.sender as usize].as_ref();
                if let Some(publisher) = p.and_then(|p| p.up_pub.as_ref())
                    && publisher.send_copy(*m).is_err()
                {
                    warn!(
                        slot = m.header.sender,
                        "a proxy could not publish to the world"
                    );
                }
                self.world.bell.ring();
            }
            Action::Ready(w) => {
                if self.core.ready_in(w) {
                    send_frames(&self.down, [Frame::Ready(w)])?;
                }
            }
            // Relayed at once: down before any phase the world sends after the sender's word.
            Action::Peer(v) => {
                if self.core.peer_in(&v) {
                    send_frames(&self.down, [Frame::Peer(v)])?;
                }
            }
            Action::Away { slot, gone } => {
                self.away.set(slot, gone);
                if gone {
                    // The world looks at once rather than at its next periodic look.
                    self.world.bell.ring();
                }
            }
            Action::Finish => return Ok(true),
        }
        Ok(false)
    }
}

pub(crate) fn run(
    args: &BridgeArgs,
    remote: &[AgentId],
    session: zenoh::Session,
    wake: Wake,
    stop: Arc<AtomicBool>,
) -> Result<(), BridgeError> {
    let env = MissionEnv::new(&args.mission)?;
    // The world writes the mission file once it has made the services.
    let file = env.read_mission(args.join_timeout)?;
    let file_text = crate::mission::text(&file)?;
    let m = file.mission()?;
    let params = m.params;
    if let Some(a) = remote.iter().find(|a| params.slot_of(**a).is_none()) {
        return Err(BridgeError::NotAnAgent(*a, args.mission.clone()));
    }
    let here = params
        .agents()
        .iter()
        .map(|a| !remote.contains(a))
        .collect();
    let deadline = Instant::now() + args.join_timeout;
    let (world, subs) = World::open(&env, &params, deadline)?;
    // What the bridge says of the remote agents, in the bells file (the world made it first).
    let slots: Vec<usize> = remote
        .iter()
        .filter_map(|a| params.slot_of(*a).map(|s| s as usize))
        .collect();
    let away = Away::new(&Bells::open(&env, deadline)?, &slots);
    let net = Net::new(session.clone(), Keys::new(&env.name), wake.poke());
    let answer_within = Duration::from_millis(m.runtime.phase_deadline_ms);
    let mut core = Core::new(env.clone(), params.clone(), net, here, subs, answer_within);
    let listeners = core.open_proxies(true, deadline)?;
    let down = core.net.publisher(core.net.keys.down())?;
    let _declared = declare(&core)?;
    let mut live = crate::watch::Relay::new(&session, &env.name)?;
    let mut home = Home::new(&params, remote);
    info!(mission = %env.name, remote = remote.len(), "bridge up: waiting for remote agents");
    let mut hands = Hands {
        core,
        world,
        away,
        down,
    };
    let served = with_waits(&wake, &listeners, |waits| {
        serve(&mut hands, &mut home, &mut live, &file_text, waits, &stop)
    });
    let refused = hands.core.gate.refused;
    if refused > 0 {
        warn!(refused, "the bridge refused messages");
    }
    drop(listeners);
    hands.away.clear();
    drop(hands);
    let _ = session.close().wait();
    served
}

/// What the world's host declares on Zenoh, held while the bridge runs: the other hosts'
/// streams, this host's gatherers' queryables and the mission file's, the watch on the other
/// hosts' tokens and their agents', and the world's own token.
fn declare(core: &Core) -> Result<impl Sized + use<>, BridgeError> {
    let (net, keys) = (&core.net, &core.net.keys);
    let token = net
        .session
        .liveliness()
        .declare_token(keys.alive("world"))
        .wait()
        .map_err(|e| BridgeError::zenoh("declaring the world's liveliness", e))?;
    Ok((
        net.subscribe_ups()?,
        core.declare_gatherers()?,
        net.queryable(keys.mission(), "the mission's queryable", Inbound::Mission)?,
        net.watch_alive(keys.alive("host/**"))?,
        net.watch_alive(keys.agents_alive())?,
        token,
    ))
}

/// The loop: what came from the network, then what the world published, then the requests
/// both ways, until the machine says the work is done.
fn serve(
    hands: &mut Hands,
    home: &mut Home,
    live: &mut crate::watch::Relay,
    file_text: &str,
    waits: &Waits<'_>,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    let mission_key = hands.core.net.keys.mission();
    let mut other_builds = OtherBuilds::new(hands.core.gate.slots());
    loop {
        for msg in hands.core.net.inbound() {
            let event = match msg {
                Inbound::Up(slot, bytes) => {
                    if let Some(got) = other_builds.first_of_other_build(slot, &bytes) {
                        warn!(
                            ?slot,
                            "frames of protocol version {got} (this host's: {}) come from another build of hgmp on another host, and are refused: {USE_ONE_BUILD}",
                            hgmp_proto::PROTOCOL_VERSION
                        );
                    }
                    Event::Up(slot, Frame::from_bytes(&bytes))
                }
                Inbound::Token(t, came) => Event::Token(t, came),
                Inbound::Request(to, q) => {
                    hands.core.on_query(to, q);
                    continue;
                }
                Inbound::Reply(id, b) => {
                    hands.core.on_reply(id, b);
                    continue;
                }
                Inbound::Mission(q) => {
                    let _ = q.reply(&mission_key, file_text.to_owned()).wait();
                    continue;
                }
                // Nobody here subscribes to `down`.
                Inbound::Down(_) => continue,
            };
            if let Some(a) = home.on(&mut hands.core.gate, event) {
                hands.act(a)?;
            }
        }
        let phases = hands.world.forward(&mut hands.core, &hands.down)?;
        for p in phases {
            home.on(&mut hands.core.gate, Event::Phase(p.phase));
        }
        hands.core.send_requests()?;
        hands.core.poll_requests();
        live.pump(&hands.core.env);
        let refused = u32::try_from(hands.core.gate.refused).unwrap_or(u32::MAX);
        hands.away.set_refused(refused);
        let now = Instant::now();
        let stop = stop.load(Ordering::Relaxed);
        if let Some(a) = home.on(&mut hands.core.gate, Event::Idle { now, stop })
            && hands.act(a)?
        {
            return Ok(());
        }
        waits.wait(Duration::from_millis(100));
    }
}
