//! A hostile process for tests: it opens a running mission's services as one more iceoryx2 node
//! (no cooperation from the mission's processes) and sends what an honest agent never would:
//!
//! - **forged** messages: the right mission id, tick and kind, claiming another agent's slot
//!   (phase results on `up`, readiness on `ready`, requests to every gatherer);
//! - **stale** ones: honest messages it overheard on `up`, replayed ticks later; future ticks;
//!   another mission's id; other protocol versions; unknown kinds;
//! - **malformed** ones: unknown enum tags, task ids, tiles and slots out of range, shares and
//!   bids that are NaN, infinite, negative or above 1, lengths beyond the arrays;
//! - a **flood**: thousands of samples on `up` per tick, and requests to the gatherers'
//!   request/response services as fast as their limits allow;
//! - **forged joins**: a JOIN for every slot that already joined (a copy of the honest one, pid
//!   included), while the world is still waiting for joins;
//! - under an allocator that claims (greedy, CBBA, a user's): **peer messages** in every
//!   gatherer's name on the `peer` service (a bidder that wins everything, stale, from another
//!   mission, malformed) and **claims** of the announced tasks in every gatherer's name;
//! - **scribbled bells**: every third tick it attacks, every cell of the mission's bells file overwritten
//!   (sleepers forgotten, sequences moved, every door marked evented).
//!
//! None of it may change the outcome for the honest agents; the world counts what it refuses
//! in `mission.invalid_messages`. The fixture never claims a slot that has not joined yet
//! (first join wins, so that would take the slot: a limit documented in docs/architecture.md).

mod attacks;
mod peers;

use crate::error::IpcError;
use hgmp_model::limits::MAX_PEER_ENTRIES;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::TaskRoute;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::{ReadinessWire, ResponseWire};
use hgmp_proto::header::Header;
use hgmp_proto::hunter_to_gatherer::RequestWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase, item, phase};
use hgmp_shm::{Bell, Bells, Door, MissionEnv, Pub, RrClient, S, Sub};
use iceoryx2::prelude::*;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How hard to push.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Garbage samples on `up` per phase signal.
    pub flood: usize,
    /// Requests to each gatherer per phase signal (forged, malformed and flooding).
    pub requests: usize,
    /// Give up when no phase signal came for this long (the world is gone).
    pub silence: Duration,
    /// Only the attacks on an allocator's traffic (peer messages, claims): what the world
    /// refuses then is theirs alone.
    pub allocator_only: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            flood: 2000,
            requests: 100,
            silence: Duration::from_secs(20),
            allocator_only: false,
        }
    }
}

/// What the fixture sent.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right mission, tick and kind, someone else's slot (`up`).
    pub forged: u64,
    /// Replays of overheard messages, other ticks, missions, versions and kinds (`up`).
    pub stale: u64,
    /// Bad tags, ranges, numbers and lengths (`up`).
    pub malformed: u64,
    /// Flood samples on `up`.
    pub flood: u64,
    /// Forged JOINs for slots that had joined.
    pub joins: u64,
    /// Readiness messages on `ready` (forged and malformed).
    pub readiness: u64,
    /// Requests sent to gatherers.
    pub requests: u64,
    /// Slices on the gatherers' `peer` service (allocators that claim only).
    pub peers: u64,
    /// Claims in gatherers' names on `up` (allocators that claim only).
    pub claims: u64,
    /// Times the bells file was scribbled on.
    pub bells: u64,
    /// Of those, answered with anything but REFUSED (must stay 0).
    pub requests_answered: u64,
    /// Ticks the fixture attacked (it skips phases it is too slow for), the first and the last.
    pub ticks: u32,
    pub first_tick: Option<u32>,
    pub last_tick: u32,
}

impl Stats {
    /// Every message sent.
    pub fn total(&self) -> u64 {
        self.forged
            + self.stale
            + self.malformed
            + self.flood
            + self.joins
            + self.readiness
            + self.requests
            + self.peers
            + self.claims
    }
}

/// The fixture's ports on one mission. Not `Send` (iceoryx2 ports): create and run it in the
/// same thread.
pub struct Hostile {
    mission: u64,
    agents: Vec<AgentId>,
    hunters: u32,
    gatherers: u32,
    cells: u32,
    tasks: u32,
    opts: Options,
    stats: Stats,
    phase_sub: Sub<Phase>,
    up_sub: hgmp_shm::UpSub,
    /// A publisher on every shard of `up`: a message goes on the shard of the slot it names.
    up_pubs: Vec<Pub<ToWorld>>,
    board_sub: Sub<[BoardItem]>,
    obs_sub: Sub<[ObservationWire]>,
    ready_pub: Pub<ReadinessWire>,
    /// The gatherers' `peer` service, if the mission's allocator has one.
    peer_pub: Option<Pub<[PeerWire]>>,
    clients: Vec<RrClient>,
    pending: VecDeque<Pending>,
    world_notifier: Bell,
    agent_notifiers: Vec<Bell>,
    bells: Bells,
    /// Honest messages overheard on `up`, replayed later.
    overheard: VecDeque<ToWorld>,
    /// Honest JOINs seen, by slot, with when: forged copies follow a little later.
    joins_seen: Vec<Option<(ToWorld, Instant)>>,
    joins_forged: Vec<bool>,
    /// (hunter, task) of the last board's announcements.
    announced: Vec<(u32, u32)>,
    counter: u64,
    _factories: Vec<Box<dyn std::any::Any>>,
    node: Node<S>,
}

type Pending = iceoryx2::pending_response::PendingResponse<S, RequestWire, (), ResponseWire, ()>;

fn open<T>(what: &str, r: Result<T, impl std::fmt::Debug>) -> Result<T, IpcError> {
    r.map_err(|e| IpcError::iox(format!("hostile port {what}"), e))
}

impl Hostile {
    /// Wait (up to `timeout`) for the world of `env` to create its services, and open them.
    pub fn attach(env: &MissionEnv, opts: Options, timeout: Duration) -> Result<Self, IpcError> {
        let file = env.read_mission(timeout)?;
        let params = file.mission()?.params;
        let agents = params.agents();
        let deadline = Instant::now() + timeout;
        let node = hgmp_shm::node(env, "hostile")?;
        let phase = hgmp_shm::open_pubsub::<Phase>(&node, env, "phase", deadline)?;
        let up = hgmp_shm::open_up_all(&node, env, agents.len(), deadline)?;
        let board = hgmp_shm::open_slices::<BoardItem>(&node, env, "board", deadline)?;
        let obs = hgmp_shm::open_slices::<ObservationWire>(&node, env, "obs", deadline)?;
        let ready = hgmp_shm::open_pubsub::<ReadinessWire>(&node, env, "ready", deadline)?;
        let phase_sub = open("phase", phase.subscriber_builder().create())?;
        let up_sub = hgmp_shm::UpSub::create(&up)?;
        let up_pubs = up
            .iter()
            .map(|f| open("up", f.publisher_builder().create()))
            .collect::<Result<_, _>>()?;
        let board_sub = open("board", board.subscriber_builder().create())?;
        let obs_sub = open("obs", obs.subscriber_builder().create())?;
        let ready_pub = open("ready", ready.publisher_builder().create())?;
        let peer = if params.route() == TaskRoute::Claims {
            Some(hgmp_shm::open_slices::<PeerWire>(
                &node, env, "peer", deadline,
            )?)
        } else {
            None
        };
        let peer_pub = match &peer {
            Some(f) => Some(open(
                "peer",
                f.publisher_builder()
                    .initial_max_slice_len(2 * MAX_PEER_ENTRIES)
                    .allocation_strategy(AllocationStrategy::PowerOfTwo)
                    .create(),
            )?),
            None => None,
        };
        let mut factories: Vec<Box<dyn std::any::Any>> = vec![
            Box::new(phase),
            Box::new(up),
            Box::new(board),
            Box::new(obs),
            Box::new(ready),
        ];
        if let Some(f) = peer {
            factories.push(Box::new(f));
        }
        let gatherers = agents.iter().filter(|a| a.role == Role::Gatherer).count() as u32;
        let hunters = agents.iter().filter(|a| a.role == Role::Hunter).count() as u32;
        let mut clients = Vec::new();
        for j in 0..gatherers {
            let rr = hgmp_shm::open_gatherer(&node, env, j, deadline)?;
            clients.push(open("client", rr.client_builder().create())?);
            factories.push(Box::new(rr));
        }
        let world_notifier = hgmp_shm::bell(&node, env, Door::World, deadline)?;
        let agent_notifiers = (0..agents.len())
            .map(|slot| hgmp_shm::bell(&node, env, Door::Slot(slot as u32), deadline))
            .collect::<Result<_, _>>()?;
        let n = agents.len();
        let bells = Bells::open(env, deadline)?;
        Ok(Hostile {
            mission: env.id,
            hunters,
            gatherers,
            cells: params.grid_width * params.grid_height,
            tasks: params.tasks,
            agents,
            opts,
            stats: Stats::default(),
            phase_sub,
            up_sub,
            up_pubs,
            board_sub,
            obs_sub,
            ready_pub,
            peer_pub,
            clients,
            pending: VecDeque::new(),
            world_notifier,
            agent_notifiers,
            bells,
            overheard: VecDeque::new(),
            joins_seen: vec![None; n],
            joins_forged: vec![false; n],
            announced: Vec::new(),
            counter: 0,
            _factories: factories,
            node,
        })
    }

    /// Attack until the world finishes or aborts the mission, `stop` is set, or the world has
    /// been silent for `Options::silence`. Returns what was sent.
    pub fn run(mut self, stop: &AtomicBool) -> Result<Stats, IpcError> {
        let mut last_phase = Instant::now();
        let mut started = false;
        while !stop.load(Ordering::Relaxed) {
            self.overhear()?;
            if !started && !self.opts.allocator_only {
                self.forge_joins();
            }
            let mut ended = false;
            // Only the newest phase: an attack on a phase that is over tests nothing new.
            let mut newest = None;
            while let Some(s) = self
                .phase_sub
                .receive()
                .map_err(|e| IpcError::iox("hostile: receiving a phase", e))?
            {
                let p = *s.payload();
                drop(s);
                last_phase = Instant::now();
                match p.phase {
                    phase::FINISH | phase::ABORT => ended = true,
                    phase::START => started = true,
                    _ => {
                        started = true;
                        newest = Some(p);
                    }
                }
            }
            if let Some(p) = newest.filter(|_| !ended) {
                self.attack(p)?;
            }
            if ended || last_phase.elapsed() > self.opts.silence {
                break;
            }
            if hgmp_shm::termination_requested(&self.node) {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        Ok(self.stats)
    }

    /// Read `up` (what honest agents say): JOINs to copy, messages to replay.
    fn overhear(&mut self) -> Result<(), IpcError> {
        while let Some(s) = self
            .up_sub
            .receive()
            .map_err(|e| IpcError::iox("hostile: receiving on up", e))?
        {
            if s.header().node_id() == *self.node.id() {
                continue;
            }
            let m = *s.payload();
            let slot = m.header.sender as usize;
            if m.header.kind == kind::JOIN && slot < self.joins_seen.len() {
                self.joins_seen[slot].get_or_insert((m, Instant::now()));
            } else if m.header.mission == self.mission {
                self.overheard.push_back(m);
                if self.overheard.len() > 64 {
                    self.overheard.pop_front();
                }
            }
        }
        Ok(())
    }

    /// A copy of each honest JOIN, sent from this node once the world has surely read the
    /// honest one (first join wins: a JOIN for a slot nobody holds yet would take it).
    fn forge_joins(&mut self) {
        for slot in 0..self.joins_seen.len() {
            let Some((m, seen)) = self.joins_seen[slot] else {
                continue;
            };
            if self.joins_forged[slot] || seen.elapsed() < Duration::from_millis(50) {
                continue;
            }
            self.joins_forged[slot] = true;
            let mut wrong_pid = m;
            wrong_pid.pid_or_phase = std::process::id();
            for j in [m, wrong_pid, m] {
                self.up(j, |s| &mut s.joins);
            }
            self.world_notifier.ring();
        }
    }

    fn up(&mut self, m: ToWorld, what: fn(&mut Stats) -> &mut u64) {
        let shard = hgmp_shm::up_shard(m.header.sender, self.agents.len());
        if self.up_pubs[shard].send_copy(m).is_ok() {
            *what(&mut self.stats) += 1;
        }
    }

    fn header(&self, tick: u32, sender: u32, kind: u16) -> Header {
        Header::new(self.mission, tick, sender, kind)
    }

    /// A pseudo-random number (no model stream is touched).
    fn next(&mut self) -> u64 {
        self.counter = self
            .counter
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.counter >> 17
    }

    /// Everything at once, for the phase `p` that just began.
    fn attack(&mut self, p: Phase) -> Result<(), IpcError> {
        let tick = p.header.tick;
        if p.phase == phase::OBSERVE {
            // Drain observations (nothing to learn: only keep the buffer short).
            while self
                .obs_sub
                .receive()
                .map_err(|e| IpcError::iox("hostile: obs", e))?
                .is_some()
            {}
        }
        if self.opts.allocator_only {
            self.count_tick(tick);
            if p.phase == phase::READY {
                self.read_board()?;
                self.peers(tick);
            }
            if matches!(p.phase, phase::READY | phase::MOVE) {
                self.claims(tick);
            }
            return Ok(());
        }
        if self.count_tick(tick) {
            // A flood once a tick, whatever phase the fixture caught.
            self.flood(tick);
            if self.stats.ticks % 3 == 1 {
                let salt = self.next() as u32 | 1;
                self.bells.scribble(salt);
                self.stats.bells += 1;
            }
        }
        if p.phase == phase::READY {
            self.read_board()?;
        }
        let kinds: &[u16] = match p.phase {
            phase::OBSERVE | phase::ANNOUNCE => &[kind::ANNOUNCE, kind::DONE],
            phase::READY | phase::MOVE => &[kind::STEP, kind::DONE],
            _ => &[kind::REPORT, kind::DONE],
        };
        self.forged(tick, p.phase, kinds);
        self.stale(tick, p.phase);
        self.malformed(tick, kinds);
        self.world_notifier.ring();
        if p.phase == phase::READY {
            self.readiness(tick);
        }
        if matches!(p.phase, phase::READY | phase::NEGOTIATE) {
            self.requests(tick);
        }
        if p.phase == phase::READY {
            self.peers(tick);
        }
        if matches!(p.phase, phase::READY | phase::MOVE) {
            self.claims(tick);
        }
        Ok(())
    }

    /// Count `tick` if it is a new one; whether it was.
    fn count_tick(&mut self, tick: u32) -> bool {
        let new = self.stats.first_tick.is_none() || tick > self.stats.last_tick;
        if new {
            self.stats.ticks += 1;
            self.stats.first_tick.get_or_insert(tick);
            self.stats.last_tick = tick;
        }
        new
    }

    fn read_board(&mut self) -> Result<(), IpcError> {
        while let Some(s) = self
            .board_sub
            .receive()
            .map_err(|e| IpcError::iox("hostile: board", e))?
        {
            if hgmp_proto::convert::is_involved_list(s.payload()) {
                continue; // phase 4's list of the hunters involved
            }
            self.announced = s
                .payload()
                .iter()
                .filter(|w| w.item == item::ANNOUNCEMENT)
                .map(|w| (w.agent, w.task))
                .collect();
        }
        Ok(())
    }
}
