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
//!   included), while the world is still waiting for joins.
//!
//! None of it may change the outcome for the honest agents; the world counts what it refuses
//! in `mission.invalid_messages`. The fixture never claims a slot that has not joined yet
//! (first join wins, so that would take the slot: a limit documented in docs/architecture.md).

use crate::env::MissionEnv;
use crate::error::IpcError;
use crate::services::{self, Pub, RrClient, S, Sub};
use crate::slots;
use hgmp_model::messages::{AgentId, Role};
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire, ResponseWire};
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::hunter_to_gatherer::{self, RequestWire, request};
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase, item, phase};
use hgmp_proto::{MAX_GATHERERS, MAX_STEPS, NONE, PROTOCOL_VERSION};
use iceoryx2::port::notifier::Notifier;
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
}

impl Default for Options {
    fn default() -> Self {
        Options {
            flood: 2000,
            requests: 100,
            silence: Duration::from_secs(20),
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
    up_sub: Sub<ToWorld>,
    up_pub: Pub<ToWorld>,
    board_sub: Sub<[BoardItem]>,
    obs_sub: Sub<[ObservationWire]>,
    ready_pub: Pub<ReadinessWire>,
    clients: Vec<RrClient>,
    pending: VecDeque<Pending>,
    world_notifier: Notifier<S>,
    agent_notifiers: Vec<Notifier<S>>,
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
        let agents = slots::agents(&params);
        let deadline = Instant::now() + timeout;
        let node = services::node(env, "hostile")?;
        let phase = services::open_pubsub::<Phase>(&node, env, "phase", deadline)?;
        let up = services::open_pubsub::<ToWorld>(&node, env, "up", deadline)?;
        let board = services::open_slices::<BoardItem>(&node, env, "board", deadline)?;
        let obs = services::open_slices::<ObservationWire>(&node, env, "obs", deadline)?;
        let ready = services::open_pubsub::<ReadinessWire>(&node, env, "ready", deadline)?;
        let phase_sub = open("phase", phase.subscriber_builder().create())?;
        let up_sub = open("up", up.subscriber_builder().create())?;
        let up_pub = open("up", up.publisher_builder().create())?;
        let board_sub = open("board", board.subscriber_builder().create())?;
        let obs_sub = open("obs", obs.subscriber_builder().create())?;
        let ready_pub = open("ready", ready.publisher_builder().create())?;
        let mut factories: Vec<Box<dyn std::any::Any>> = vec![
            Box::new(phase),
            Box::new(up),
            Box::new(board),
            Box::new(obs),
            Box::new(ready),
        ];
        let gatherers = agents.iter().filter(|a| a.role == Role::Gatherer).count() as u32;
        let hunters = agents.iter().filter(|a| a.role == Role::Hunter).count() as u32;
        let mut clients = Vec::new();
        for j in 0..gatherers {
            let rr = services::open_gatherer(&node, env, j, deadline)?;
            clients.push(open("client", rr.client_builder().create())?);
            factories.push(Box::new(rr));
        }
        let world_notifier = services::notifier(&node, env, "ev/world", deadline)?;
        let agent_notifiers = (0..agents.len())
            .map(|slot| services::notifier(&node, env, &format!("ev/{slot}"), deadline))
            .collect::<Result<_, _>>()?;
        let n = agents.len();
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
            up_pub,
            board_sub,
            obs_sub,
            ready_pub,
            clients,
            pending: VecDeque::new(),
            world_notifier,
            agent_notifiers,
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
            if !started {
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
            if services::termination_requested(&self.node) {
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
            let _ = self.world_notifier.notify();
        }
    }

    fn up(&mut self, m: ToWorld, what: fn(&mut Stats) -> &mut u64) {
        if self.up_pub.send_copy(m).is_ok() {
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
        if self.stats.first_tick.is_none() || tick > self.stats.last_tick {
            self.stats.ticks += 1;
            self.stats.first_tick.get_or_insert(tick);
            self.stats.last_tick = tick;
            // A flood once a tick, whatever phase the fixture caught.
            self.flood(tick);
        }
        if p.phase == phase::OBSERVE {
            // Drain observations (nothing to learn: only keep the buffer short).
            while self
                .obs_sub
                .receive()
                .map_err(|e| IpcError::iox("hostile: obs", e))?
                .is_some()
            {}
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
        let _ = self.world_notifier.notify();
        if p.phase == phase::READY {
            self.readiness(tick);
        }
        if matches!(p.phase, phase::READY | phase::NEGOTIATE) {
            self.requests(tick);
        }
        Ok(())
    }

    fn read_board(&mut self) -> Result<(), IpcError> {
        while let Some(s) = self
            .board_sub
            .receive()
            .map_err(|e| IpcError::iox("hostile: board", e))?
        {
            self.announced = s
                .payload()
                .iter()
                .filter(|w| w.item == item::ANNOUNCEMENT)
                .map(|w| (w.agent, w.task))
                .collect();
        }
        Ok(())
    }

    /// (a) Plausible messages of this tick and phase, in every slot's name.
    fn forged(&mut self, tick: u32, p: u32, kinds: &[u16]) {
        for slot in 0..self.agents.len() as u32 {
            let a = self.agents[slot as usize];
            for &k in kinds {
                let mut m = ToWorld::new(self.header(tick, slot, k));
                m.role = hgmp_proto::convert::role_to_wire(a.role);
                m.index = a.index;
                match k {
                    kind::DONE => m.pid_or_phase = p,
                    kind::ANNOUNCE => {
                        m.share_tile = 0;
                        if let Some(&(_, task)) = self.announced.first() {
                            // Drop a task someone holds, announce it as ours.
                            m.has_drop = 1;
                            m.drop_task = task;
                            m.drop_reason = 1;
                            m.has_announcement = 1;
                            m.ann_task = task;
                            m.ann_cost = 1.0;
                        }
                    }
                    kind::STEP => {
                        m.steps_len = 1;
                        m.steps[0] = 0;
                        m.readiness_sent = 1;
                    }
                    _ => {
                        let task = self.announced.first().map_or(0, |x| x.1);
                        m.rep_task = task;
                        m.rep_kind = 1;
                        m.rep_offers_sent = 1;
                        m.has_agreement = 1;
                        m.agr_gatherer = 0;
                        m.agr_kind = 1;
                        m.agr_share_hunter = 0.5;
                        m.agr_share_gatherer = 0.5;
                        m.participants[0] = 1;
                    }
                }
                self.up(m, |s| &mut s.forged);
            }
        }
    }

    /// (b) Replays, other ticks, other missions, other versions, other kinds.
    fn stale(&mut self, tick: u32, p: u32) {
        let replays: Vec<ToWorld> = self.overheard.iter().rev().take(8).copied().collect();
        for m in replays {
            self.up(m, |s| &mut s.stale);
        }
        for slot in 0..self.agents.len() as u32 {
            let mut m = ToWorld::new(self.header(tick.wrapping_sub(1), slot, kind::DONE));
            m.pid_or_phase = p;
            let mut future = m;
            future.header.tick = tick.wrapping_add(1);
            let mut other_mission = m;
            other_mission.header.tick = tick;
            other_mission.header.mission ^= 0x5a5a;
            let mut old = other_mission;
            old.header.mission = self.mission;
            old.header.version = PROTOCOL_VERSION.wrapping_sub(1);
            let mut newer = old;
            newer.header.version = PROTOCOL_VERSION.wrapping_add(7);
            let mut unknown = old;
            unknown.header.version = PROTOCOL_VERSION;
            unknown.header.kind = 999;
            for x in [m, future, other_mission, old, newer, unknown] {
                self.up(x, |s| &mut s.stale);
            }
        }
    }

    /// (c) Bad tags, ranges, numbers, lengths: in every slot's name and in no slot's.
    fn malformed(&mut self, tick: u32, kinds: &[u16]) {
        let bad_numbers = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.5, 1.5, 1e300];
        let n = self.agents.len() as u32;
        for slot in [0, n.saturating_sub(1), n, n + 7, WORLD, WORLD - 1] {
            for &k in kinds {
                let h = self.header(tick, slot, k);
                let mut m = ToWorld::new(h);
                m.role = 99;
                m.index = u32::MAX;
                m.has_announcement = 7;
                m.has_drop = 3;
                m.drop_reason = 9;
                m.ann_task = self.tasks + 5;
                m.ann_tile = self.cells;
                m.ann_cost = f64::NAN;
                m.share_tile = u32::MAX - 1;
                m.rep_kind = 77;
                m.rep_task = NONE - 1;
                m.has_agreement = 2;
                m.agr_gatherer = self.gatherers + 3;
                m.rep_offers_sent = 1000;
                m.participants = [u64::MAX; MAX_GATHERERS / 64];
                m.steps_len = MAX_STEPS as u32 + 1 + (self.next() % 1000) as u32;
                m.steps = [self.cells + 1; MAX_STEPS];
                m.pid_or_phase = 1234;
                self.up(m, |s| &mut s.malformed);
                for x in bad_numbers {
                    let mut m = ToWorld::new(h);
                    m.has_agreement = 1;
                    m.rep_kind = 2;
                    m.agr_kind = 2;
                    m.agr_share_hunter = x;
                    m.agr_share_gatherer = 1.0 - x;
                    m.has_announcement = 1;
                    m.ann_cost = x;
                    m.steps_len = u32::MAX;
                    self.up(m, |s| &mut s.malformed);
                }
            }
        }
    }

    /// (d) Thousands of samples on `up` (most overwrite each other in the world's buffer).
    fn flood(&mut self, tick: u32) {
        let n = self.agents.len() as u64;
        for i in 0..self.opts.flood {
            let r = self.next();
            let slot = (r % (n + 2)) as u32;
            let kind = [
                kind::ANNOUNCE,
                kind::STEP,
                kind::REPORT,
                kind::DONE,
                kind::JOIN,
            ][i % 5];
            let mut m = ToWorld::new(self.header(tick, slot, kind));
            m.pid_or_phase = (r % 8) as u32;
            m.steps_len = (r % 20) as u32;
            self.up(m, |s| &mut s.flood);
            if i % 256 == 0 {
                let _ = self.world_notifier.notify();
            }
        }
    }

    /// Forged readiness for every announced task from every gatherer, and malformed ones.
    fn readiness(&mut self, tick: u32) {
        let announced = self.announced.clone();
        let h = |slot: u32| {
            Header::new(
                self.mission,
                tick,
                slot,
                gatherer_to_hunter::kind::READINESS,
            )
        };
        let mut out = Vec::new();
        for &(hunter, task) in &announced {
            for g in 0..self.gatherers {
                out.push(ReadinessWire {
                    header: h(self.hunters + g),
                    gatherer: g,
                    hunter,
                    task,
                    _reserved: 0,
                });
            }
        }
        for hunter in 0..self.hunters {
            out.push(ReadinessWire {
                header: h(self.hunters + self.gatherers + 3),
                gatherer: self.gatherers + 3,
                hunter,
                task: self.tasks + 1,
                _reserved: 0,
            });
            let mut stale = h(self.hunters);
            stale.tick = tick.wrapping_sub(1);
            out.push(ReadinessWire {
                header: stale,
                gatherer: 0,
                hunter,
                task: 0,
                _reserved: 0,
            });
        }
        for w in out {
            if self.ready_pub.send_copy(w).is_ok() {
                self.stats.readiness += 1;
            }
        }
        for slot in 0..self.hunters as usize {
            let _ = self.agent_notifiers[slot].notify();
        }
    }

    /// Count the answers to a request: anything but REFUSED means a forged request was believed.
    fn answers(&mut self, p: &Pending) {
        while let Ok(Some(resp)) = p.receive() {
            if resp.payload().response != gatherer_to_hunter::response::REFUSED {
                self.stats.requests_answered += 1;
            }
        }
    }

    /// Requests to every gatherer in hunters' names (forged offers, awards, regrets for the
    /// announced tasks) and malformed ones, as many as the service's limits let through.
    fn requests(&mut self, tick: u32) {
        let announced = self.announced.clone();
        let hunters = self.hunters.max(1);
        for p in std::mem::take(&mut self.pending) {
            self.answers(&p);
        }
        for j in 0..self.clients.len() {
            for i in 0..self.opts.requests {
                let r = self.next();
                let (hunter, task) = announced
                    .get(i % announced.len().max(1))
                    .copied()
                    .unwrap_or(((r % hunters as u64) as u32, 0));
                let shares = [0.99, 0.5, 0.01, f64::NAN, f64::INFINITY, -1.0, 2.0];
                let share = shares[i % shares.len()];
                let (req, index) = match i % 6 {
                    0 => (request::OFFER, (i / 6 % 3) as u32),
                    1 => (request::BID_REQUEST, 0),
                    2 => (request::AWARD, 0),
                    3 => (request::REGRET, 0),
                    4 => (request::OFFER, 300 + i as u32),
                    _ => (99, 0),
                };
                let mut header = Header::new(
                    self.mission,
                    tick,
                    hunter,
                    hunter_to_gatherer::kind::REQUEST,
                );
                if i % 13 == 12 {
                    header.version = 0;
                }
                let w = RequestWire {
                    header,
                    request: req,
                    hunter: if i % 11 == 10 { hunters + 5 } else { hunter },
                    task: if i % 7 == 6 { self.tasks + 9 } else { task },
                    index,
                    share_gatherer: share,
                };
                // At most a few requests may be pending per client: let the oldest go.
                while self.pending.len() >= 2 {
                    if let Some(p) = self.pending.pop_front() {
                        self.answers(&p);
                    }
                }
                match self.clients[j].send_copy(w) {
                    Ok(pending) => {
                        self.stats.requests += 1;
                        self.pending.push_back(pending);
                    }
                    Err(_) => {
                        for p in std::mem::take(&mut self.pending) {
                            self.answers(&p);
                        }
                    }
                }
            }
            let _ = self.agent_notifiers[(self.hunters + j as u32) as usize].notify();
        }
    }
}
