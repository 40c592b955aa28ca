//! The bridge on the world's host: a proxy for every agent that joins from elsewhere, and the
//! world's phases, observations, board and this host's readiness sent down to the other hosts.

use crate::codec::Frame;
use crate::proxy::{self, BUDGET, Core, Inbound, Proxy, send_frames};
use crate::wake::Wake;
use crate::{BridgeArgs, BridgeError};
use hgmp_ipc::MissionEnv;
use hgmp_ipc::services::{self, S, Sub};
use hgmp_model::messages::AgentId;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::convert;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase, phase};
use iceoryx2::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tracing::{info, warn};
use zenoh::Wait;

/// How long the bridge waits, after the mission's end, for the other hosts to let go.
const LINGER: Duration = Duration::from_secs(3);

pub fn run(
    args: &BridgeArgs,
    remote: &[AgentId],
    session: zenoh::Session,
    wake: Wake,
    stop: Arc<AtomicBool>,
) -> Result<(), BridgeError> {
    let env = MissionEnv::new(&args.mission)?;
    // The world writes the mission file once it has made the services.
    let file = env.read_mission(args.join_timeout)?;
    let file_text =
        serde_json::to_string(&file).map_err(|e| BridgeError::BadMissionFile(e.to_string()))?;
    let m = file.mission()?;
    let params = m.params;
    let agents = params.agents();
    for a in remote {
        if params.slot_of(*a).is_none() {
            return Err(BridgeError::NotAnAgent(*a, args.mission.clone()));
        }
    }
    let here: Vec<bool> = agents.iter().map(|a| !remote.contains(a)).collect();
    let deadline = Instant::now() + args.join_timeout;
    let node = services::node(&env, "zenoh-bridge")?;
    let port =
        |what: &str, e: &dyn std::fmt::Debug| hgmp_ipc::IpcError::iox(format!("bridge {what}"), e);
    let phase_f = services::open_pubsub::<Phase>(&node, &env, "phase", deadline)?;
    let obs_f = services::open_slices::<ObservationWire>(&node, &env, "obs", deadline)?;
    let board_f = services::open_slices::<BoardItem>(&node, &env, "board", deadline)?;
    let ready_f = services::open_pubsub(&node, &env, "ready", deadline)?;
    let phase_sub: Sub<Phase> = phase_f
        .subscriber_builder()
        .create()
        .map_err(|e| port("phase", &e))?;
    let obs_sub: Sub<[ObservationWire]> = obs_f
        .subscriber_builder()
        .create()
        .map_err(|e| port("obs", &e))?;
    let board_sub: Sub<[BoardItem]> = board_f
        .subscriber_builder()
        .create()
        .map_err(|e| port("board", &e))?;
    let ready_sub = ready_f
        .subscriber_builder()
        .create()
        .map_err(|e| port("ready", &e))?;
    let world_bell = services::bell(&node, &env, hgmp_ipc::bells::Door::World, deadline)?;
    let (tx, rx) = std::sync::mpsc::channel();
    let keys = crate::keys::Keys::new(&env.name);
    let mut core = Core::new(
        env.clone(),
        params.clone(),
        session.clone(),
        here,
        ready_sub,
        tx,
        rx,
        wake.poke(),
        Duration::from_millis(m.runtime.phase_deadline_ms),
    );
    let mut listeners = Vec::new();
    for a in remote {
        let slot = params.slot_of(*a).expect("checked above");
        let (p, l) = Proxy::open(&env, &params, *a, slot, true, deadline)?;
        core.proxies[slot as usize] = Some(p);
        listeners.push(l);
    }
    let down = core.publisher(keys.down())?;
    let _up = core.subscribe(keys.ups())?;
    let _gatherers = core.declare_gatherers()?;
    let (mtx, mpoke) = (core.tx.clone(), core.poke.clone());
    let _mission_q = session
        .declare_queryable(keys.mission())
        .callback(move |q| {
            let _ = mtx.send(Inbound::Mission(q));
            mpoke.poke();
        })
        .wait()
        .map_err(|e| BridgeError::zenoh("declaring the mission's queryable", e))?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive("world"))
        .wait()
        .map_err(|e| BridgeError::zenoh("declaring the world's liveliness", e))?;
    let _alive = core.watch_alive(keys.alive("host/**"))?;
    let _agents_alive = core.watch_alive(keys.agents_alive())?;
    let mut tokens = Tokens::new(&params, remote);
    let mut live = crate::watch::Relay::new(&session, &env.name)?;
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
    info!(mission = %env.name, remote = remote.len(), "bridge up: waiting for remote agents");
    let mut hosts = 0usize;
    let mut ended: Option<Instant> = None;
    loop {
        for msg in core.inbound() {
            match msg {
                Inbound::Stream(key, b) => match Frame::from_bytes(&b) {
                    // Each slot's frames on its own key: a host may speak only for the
                    // slots whose keys it may put on (Zenoh's access control).
                    Ok(f) if keys.up_slot(&key) != f.sender() => {
                        warn!(key, "refused a frame that speaks for another slot");
                        core.refused += 1;
                    }
                    Ok(Frame::Up(m)) => up(&mut core, &world_bell, *m),
                    Ok(Frame::Ready(w)) => {
                        if core.ready_in(w) {
                            send_frames(&down, [Frame::Ready(w)])?;
                        }
                    }
                    Ok(_) => core.refused += 1,
                    Err(e) => {
                        warn!("refused a frame from the network: {e}");
                        core.refused += 1;
                    }
                },
                Inbound::Query(q) => core.on_query(q),
                Inbound::Reply(id, b) => core.on_reply(id, b),
                Inbound::Mission(q) => {
                    let _ = q.reply(keys.mission(), file_text.clone()).wait();
                }
                Inbound::Alive(key, alive) => match keys.agent_slot(&key) {
                    Some(slot) => {
                        if tokens.seen(slot, alive, core.mission()) {
                            // The world looks at once rather than at its next periodic look.
                            world_bell.ring();
                        }
                    }
                    None if key.starts_with(&keys.alive("host/")) => {
                        hosts = if alive {
                            hosts + 1
                        } else {
                            hosts.saturating_sub(1)
                        };
                    }
                    None => core.refused += 1,
                },
            }
        }
        // Phases first, then what came before them: a phase reaches the other hosts after the
        // readiness, observations and board it is the signal for.
        let mut phases = Vec::new();
        while phases.len() < BUDGET
            && let Some(s) = phase_sub
                .receive()
                .map_err(|e| port("receiving a phase", &e))?
        {
            phases.push(*s.payload());
        }
        let ready = core.ready_out()?;
        send_frames(&down, ready)?;
        while let Some(s) = obs_sub.receive().map_err(|e| port("receiving obs", &e))? {
            let items = s.payload();
            for (slot, w) in items.iter().take(core.nodes.len()).enumerate() {
                if w.agent as usize == slot {
                    core.nodes[slot] = convert::node_from_wire(w.node);
                }
            }
            send_frames(&down, [Frame::Obs(items.to_vec())])?;
        }
        while let Some(s) = board_sub
            .receive()
            .map_err(|e| port("receiving the board", &e))?
        {
            send_frames(&down, [Frame::Board(s.payload().to_vec())])?;
        }
        for p in &phases {
            if matches!(p.phase, phase::FINISH | phase::ABORT) && ended.is_none() {
                info!(mission = %env.name, "the mission ended: the bridge lets the other hosts go");
                ended = Some(Instant::now());
            }
        }
        send_frames(&down, phases.into_iter().map(Frame::Phase))?;
        core.serve_proxies()?;
        core.poll_incoming();
        live.pump(&env);
        hgmp_ipc::away::set_refused(
            core.mission(),
            u32::try_from(core.refused).unwrap_or(u32::MAX),
        );
        if stop.load(Ordering::Relaxed) {
            break;
        }
        if let Some(t) = ended {
            // The other hosts' bridges go once their agents left; the world waits for the
            // proxies (named as the agents) to go too.
            if hosts == 0 || t.elapsed() > LINGER {
                break;
            }
        }
        proxy::wait(&ws, &listeners, &wake, Duration::from_millis(100));
    }
    drop(guards);
    if core.refused > 0 {
        warn!(refused = core.refused, "the bridge refused messages");
    }
    drop(listeners);
    hgmp_ipc::away::clear(core.mission());
    drop(core);
    let _ = session.close().wait();
    Ok(())
}

/// A message from an agent elsewhere to the world: published by its proxy.
fn up(core: &mut Core, world_bell: &hgmp_ipc::bells::Bell, mut m: ToWorld) {
    let slot = m.header.sender as usize;
    let Some(p) = core.proxies.get(slot).and_then(|p| p.as_ref()) else {
        core.refused += 1;
        return;
    };
    if m.header.kind == kind::JOIN {
        // Its process is on another host: nothing here to watch (the world skips pid 0).
        m.pid_or_phase = 0;
    }
    if let Some(publisher) = &p.up_pub
        && publisher.send_copy(m).is_err()
    {
        warn!(agent = %p.agent, "a proxy could not publish to the world");
    }
    world_bell.ring();
}

/// The remote agents' liveliness tokens, counted by slot: a slot whose last token went is gone
/// for the world (`hgmp_ipc::away`) until a token of it comes again.
struct Tokens {
    /// By slot: tokens alive (only the slots named by `--remote` count).
    alive: Vec<Option<u32>>,
}

impl Tokens {
    fn new(params: &hgmp_model::params::Params, remote: &[AgentId]) -> Tokens {
        let mut alive: Vec<Option<u32>> = vec![None; params.agents().len()];
        for a in remote {
            if let Some(s) = params.slot_of(*a) {
                alive[s as usize] = Some(0);
            }
        }
        Tokens { alive }
    }

    /// A token of `slot` came or went; true if the slot is gone now.
    fn seen(&mut self, slot: usize, came: bool, mission: u64) -> bool {
        let Some(Some(n)) = self.alive.get_mut(slot) else {
            // Not a slot of another host: a token for a local agent is noise.
            return false;
        };
        if came {
            *n += 1;
            hgmp_ipc::away::set(mission, slot, false);
            return false;
        }
        *n = n.saturating_sub(1);
        if *n > 0 {
            return false;
        }
        info!(
            slot,
            "a remote agent's liveliness token went: the world loses it"
        );
        hgmp_ipc::away::set(mission, slot, true);
        true
    }
}
