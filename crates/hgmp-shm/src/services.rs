//! The mission's iceoryx2 services: names, sizes, and the ports each process holds. The world
//! creates every service first, sized from the agent count (iceoryx2's defaults of 2 publishers,
//! 8 subscribers and 20 nodes are far too small); agents only open them.
//!
//! | service | pattern | who sends -> who receives | carries |
//! |---|---|---|---|
//! | `phase` | pub/sub | world -> all | `Phase`: tick and phase |
//! | `obs` | pub/sub, slice | world -> all | every agent's `ObservationWire` of phase 1 |
//! | `board` | pub/sub, slice | world -> all | phase 3: accepted announcements and map shares; phase 4: the hunters involved (`item::INVOLVED`) |
//! | `up/<k>` | pub/sub | agents of shard k -> world | `ToWorld`: join, announcements, reports, steps, done ([`UP_SHARD`] slots a shard) |
//! | `ready` | pub/sub | gatherers -> hunters | `ReadinessWire` of phase 3 |
//! | `gatherer/<j>` | request/response | hunters -> gatherer j | `RequestWire` -> `ResponseWire` |
//! | `peer` | pub/sub, slice | gatherers -> gatherers | `PeerWire`s of a gatherer-side allocator's messages, phase 3 (only with such an allocator) |
//! | `ev/<slot>`, `ev/world` | event | anyone -> a process that waits on a `WaitSet` | "look at your ports" |
//!
//! Beside them, the mission's bells file (`bells.rs`): a futex word per process, how local
//! processes wake each other; the events are rung too for a process that marked its door
//! evented (the Zenoh bridge's stand-ins).

use crate::bells::{Bell, Bells, Door};
use crate::env::MissionEnv;
use crate::error::ShmError;
use crate::ports::{PeerFactory, PubSub, Rr, S, Sub};
use hgmp_model::messages::{AgentId, Role};
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::gatherer_to_hunter::{ReadinessWire, ResponseWire};
use hgmp_proto::hunter_to_gatherer::RequestWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::event;
use std::time::{Duration, Instant};

/// Extra nodes and subscribers allowed beyond the mission's own processes (observers, tools).
pub(crate) const SPARE: usize = 4;

/// The counts every size is derived from.
#[derive(Clone, Copy, Debug)]
pub struct Sizes {
    pub agents: usize,
    pub hunters: usize,
    pub gatherers: usize,
}

impl Sizes {
    /// The sizes of a mission of these agents.
    pub fn of(agents: &[AgentId]) -> Sizes {
        let count = |r: Role| agents.iter().filter(|a| a.role == r).count();
        Sizes {
            agents: agents.len(),
            hunters: count(Role::Hunter),
            gatherers: count(Role::Gatherer),
        }
    }

    /// The agents, the world and its exit watcher (`world::exits`), and the spares.
    fn nodes(&self) -> usize {
        self.agents + 2 + SPARE
    }
}

/// The service factories of a mission; holding them keeps the services alive.
pub struct Services {
    pub phase: PubSub<Phase>,
    pub obs: PubSub<[ObservationWire]>,
    pub board: PubSub<[BoardItem]>,
    /// `up`'s shards, in order ([`up_shard`]).
    pub up: Vec<PubSub<ToWorld>>,
    pub ready: PubSub<ReadinessWire>,
    pub gatherers: Vec<Rr>,
    /// `ev/<slot>` for every agent slot.
    pub agent_events: Vec<event::PortFactory<S>>,
    pub world_event: event::PortFactory<S>,
    /// The mission's doorbells (made before any service, so that whoever opens a service finds
    /// them).
    pub bells: Bells,
}

/// Create every service of the mission (the world does this, before any agent starts).
pub fn create(node: &Node<S>, env: &MissionEnv, n: Sizes) -> Result<Services, ShmError> {
    let bells = Bells::create(env, n.agents)?;
    let nodes = n.nodes();
    let all = n.agents + SPARE;
    let what = |s: &str| format!("creating service {s}");
    // One shape for every publish/subscribe service: its type, publishers, subscribers, and the
    // buffer of each connection. Safe overflow on: a slow or dead subscriber never blocks a
    // publisher (DESIGN section 4).
    macro_rules! pubsub {
        ($name:expr, $ty:ty, $pubs:expr, $subs:expr, $buffer:expr) => {
            node.service_builder(&env.service($name)?)
                .publish_subscribe::<$ty>()
                .max_publishers($pubs)
                .max_subscribers($subs)
                .max_nodes(nodes)
                .subscriber_max_buffer_size($buffer)
                .history_size(0)
                .enable_safe_overflow(true)
                .create()
                .map_err(|e| ShmError::iox(what($name), e))?
        };
    }
    let phase = pubsub!("phase", Phase, 1, all, 8);
    let obs = pubsub!("obs", [ObservationWire], 1, all, 2);
    let board = pubsub!("board", [BoardItem], 1, all, 2);
    let mut up = Vec::new();
    for k in 0..up_shards(n.agents) {
        let senders = n.agents.saturating_sub(k * UP_SHARD).min(UP_SHARD) + SPARE;
        up.push(pubsub!(&up_name(k), ToWorld, senders, 1 + SPARE, 8));
    }
    let ready = pubsub!(
        "ready",
        ReadinessWire,
        n.gatherers.max(1) + SPARE,
        n.hunters.max(1) + SPARE,
        4
    );
    let mut gatherers = Vec::with_capacity(n.gatherers);
    for j in 0..n.gatherers {
        let s = format!("gatherer/{j}");
        gatherers.push(
            node.service_builder(&env.service(&s)?)
                .request_response::<RequestWire, ResponseWire>()
                .max_servers(1)
                .max_clients(n.hunters.max(1) + SPARE)
                .max_active_requests_per_client(2)
                .max_response_buffer_size(2)
                .max_nodes(nodes)
                .create()
                .map_err(|e| ShmError::iox(what(&s), e))?,
        );
    }
    let event = |s: String, listeners: usize| -> Result<event::PortFactory<S>, ShmError> {
        node.service_builder(&env.service(&s)?)
            .event()
            // Every agent, the world and the world's exit watcher.
            .max_notifiers(all + 2)
            .max_listeners(listeners)
            .max_nodes(nodes)
            .create()
            .map_err(|e| ShmError::iox(what(&s), e))
    };
    let agent_events = (0..n.agents)
        .map(|slot| event(format!("ev/{slot}"), 1 + SPARE))
        .collect::<Result<_, _>>()?;
    let world_event = event("ev/world".into(), 1 + SPARE)?;
    Ok(Services {
        phase,
        obs,
        board,
        up,
        ready,
        gatherers,
        agent_events,
        world_event,
        bells,
    })
}

/// The `peer` service of a mission whose allocator has gatherer-side messages (the claims
/// route): every gatherer publishes one slice a tick, every gatherer subscribes. A buffer of 4
/// a connection: a receiver reads its queues every tick, and a quick sender may be a tick ahead.
pub fn create_peers(node: &Node<S>, env: &MissionEnv, n: Sizes) -> Result<PeerFactory, ShmError> {
    node.service_builder(&env.service("peer")?)
        .publish_subscribe::<[hgmp_proto::gatherer_to_gatherer::PeerWire]>()
        .max_publishers(n.gatherers.max(1) + SPARE)
        .max_subscribers(n.gatherers.max(1) + SPARE)
        .max_nodes(n.nodes())
        .subscriber_max_buffer_size(4)
        .history_size(0)
        .enable_safe_overflow(true)
        .create()
        .map_err(|e| ShmError::iox("creating service peer", e))
}

/// Agent slots a shard of `up` carries. iceoryx2's subscriber looks at its publishers' queues
/// from the first at every receive, so one `up` for 500 agents cost the world ~250 looks a
/// message (a third of its CPU); a shard of 32 costs it at most 32 + [`SPARE`].
pub(crate) const UP_SHARD: usize = 32;

/// How many shards `up` has in a mission of `agents` agents.
pub(crate) fn up_shards(agents: usize) -> usize {
    agents.div_ceil(UP_SHARD).max(1)
}

/// The shard of `up` that slot `slot` sends on (a slot beyond the mission's: the last).
pub fn up_shard(slot: u32, agents: usize) -> usize {
    (slot as usize / UP_SHARD).min(up_shards(agents) - 1)
}

fn up_name(shard: usize) -> String {
    format!("up/{shard}")
}

/// Open the shard of `up` that slot `slot` of a mission of `agents` agents sends on.
pub fn open_up(
    node: &Node<S>,
    env: &MissionEnv,
    slot: u32,
    agents: usize,
    deadline: Instant,
) -> Result<PubSub<ToWorld>, ShmError> {
    open_pubsub(node, env, &up_name(up_shard(slot, agents)), deadline)
}

/// Open every shard of `up` of a mission of `agents` agents, in order.
pub fn open_up_all(
    node: &Node<S>,
    env: &MissionEnv,
    agents: usize,
    deadline: Instant,
) -> Result<Vec<PubSub<ToWorld>>, ShmError> {
    (0..up_shards(agents))
        .map(|k| open_pubsub(node, env, &up_name(k), deadline))
        .collect()
}

/// Most samples read from one shard of `up` in a row before the next is looked at: a flood on
/// one shard does not keep the world from the others.
const UP_RUN: usize = 2 * UP_SHARD;

/// A subscriber to every shard of `up`, read as one: it stays on a shard while it has
/// samples (up to [`UP_RUN`] in a row) and moves on when it has none.
pub struct UpSub {
    subs: Vec<Sub<ToWorld>>,
    next: std::cell::Cell<usize>,
    run: std::cell::Cell<usize>,
}

impl UpSub {
    pub fn create(shards: &[PubSub<ToWorld>]) -> Result<Self, ShmError> {
        let subs = shards
            .iter()
            .map(|f| f.subscriber_builder().create())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| ShmError::iox("a subscriber to up", e))?;
        Ok(UpSub {
            subs,
            next: Default::default(),
            run: Default::default(),
        })
    }

    /// The next sample of any shard; None when none has one.
    pub fn receive(&self) -> Result<Option<Sample<S, ToWorld, ()>>, iceoryx2::port::ReceiveError> {
        let n = self.subs.len();
        for _ in 0..n {
            let (next, run) = (self.next.get(), self.run.get());
            if run < UP_RUN
                && let Some(s) = self.subs[next].receive()?
            {
                self.run.set(run + 1);
                return Ok(Some(s));
            }
            self.next.set((next + 1) % n);
            self.run.set(0);
        }
        Ok(None)
    }
}

/// Open a service, retrying while the world has not created it yet; a SIGINT or SIGTERM to
/// `node`'s process meanwhile ends the wait (a process waiting for a world that will never
/// come is told so by its launcher's death, see `hgmp_ipc::launch`).
fn retry<T, E: std::fmt::Debug>(
    node: &Node<S>,
    what: &str,
    deadline: Instant,
    mut f: impl FnMut() -> Result<T, E>,
) -> Result<T, ShmError> {
    loop {
        match f() {
            Ok(v) => return Ok(v),
            Err(e) if Instant::now() >= deadline => {
                return Err(ShmError::iox(format!("opening {what}"), e));
            }
            Err(_) if crate::nodes::termination_requested(node) => {
                return Err(ShmError::Interrupted);
            }
            Err(_) => std::thread::sleep(Duration::from_millis(1)),
        }
    }
}

/// Open a publish/subscribe service.
pub fn open_pubsub<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    env: &MissionEnv,
    name: &str,
    deadline: Instant,
) -> Result<PubSub<T>, ShmError> {
    let sn = env.service(name)?;
    retry(node, name, deadline, || {
        node.service_builder(&sn).publish_subscribe::<T>().open()
    })
}

/// Open a publish/subscribe service of slices.
pub fn open_slices<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    env: &MissionEnv,
    name: &str,
    deadline: Instant,
) -> Result<PubSub<[T]>, ShmError> {
    let sn = env.service(name)?;
    retry(node, name, deadline, || {
        node.service_builder(&sn).publish_subscribe::<[T]>().open()
    })
}

/// Open the event service `name`, retrying until `deadline`.
fn open_event(
    node: &Node<S>,
    env: &MissionEnv,
    name: &str,
    deadline: Instant,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, ShmError> {
    let sn = env.service(name)?;
    retry(node, name, deadline, || {
        node.service_builder(&sn).event().open()
    })
}

/// A bell that wakes the process at `door`: its futex cell, and a notifier of its iceoryx2
/// event if it waits on that.
pub fn bell(
    node: &Node<S>,
    env: &MissionEnv,
    door: Door,
    deadline: Instant,
) -> Result<Bell, ShmError> {
    let bells = Bells::open(env, deadline)?;
    // Doors are marked evented before any agent starts (the bridges make their stand-ins
    // first): a door that is not is never rung through its event, so most bells open no
    // iceoryx2 port at all.
    let Some(name) = door.event_name().filter(|_| bells.evented(door)) else {
        return Ok(Bell::new(bells, door, None));
    };
    let event = open_event(node, env, &name, deadline)?
        .notifier_builder()
        .create()
        .map_err(|e| ShmError::iox(format!("notifier on {name}"), e))?;
    Ok(Bell::new(bells, door, Some(event)))
}

/// Open the iceoryx2 event of `door` and make its listener, for a process that waits on a
/// `WaitSet`: its door is marked evented, so that bells ring the event too.
pub fn listener(
    node: &Node<S>,
    env: &MissionEnv,
    door: Door,
    deadline: Instant,
) -> Result<Listener<S>, ShmError> {
    let bells = Bells::open(env, deadline)?;
    let name = door
        .event_name()
        .ok_or_else(|| ShmError::iox("a listener", "everyone's door has no iceoryx2 event"))?;
    let l = open_event(node, env, &name, deadline)?
        .listener_builder()
        .create()
        .map_err(|e| ShmError::iox(format!("listener on {name}"), e))?;
    bells.wait_by_event(door);
    Ok(l)
}

/// Open gatherer `j`'s request/response service.
pub fn open_gatherer(
    node: &Node<S>,
    env: &MissionEnv,
    j: u32,
    deadline: Instant,
) -> Result<Rr, ShmError> {
    let name = format!("gatherer/{j}");
    let sn = env.service(&name)?;
    retry(node, &name, deadline, || {
        node.service_builder(&sn)
            .request_response::<RequestWire, ResponseWire>()
            .open()
    })
}
