//! An agent process: one hunter, gatherer or generalist. It reads the mission file its world
//! wrote, opens the world's services, joins, and then reacts to the world's phase signals by
//! running `hgmp_engine::host` for itself, exactly as the in-process transport does for every
//! agent. A gatherer also answers hunters' requests whenever they come.

use crate::env::MissionEnv;
use crate::error::IpcError;
use crate::liveness::ProcId;
use crate::services::{self, Pub, RrClient, RrServer, S, Sub};
use crate::slots;
use hgmp_engine::host::{self, Agent, Peers};
use hgmp_model::explore::Discs;
use hgmp_model::messages::{
    AgentId, Announcement, GathererResponse, HunterRequest, MapShare, Readiness, Role,
};
use hgmp_model::params::Params;
use hgmp_proto::agent_to_world::{self, ToWorld};
use hgmp_proto::convert::{self, Board, Expect};
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire};
use hgmp_proto::header::Header;
use hgmp_proto::hunter_to_gatherer;
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, Phase, phase};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

/// How an agent process ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Exit {
    /// The world finished the mission.
    Finished,
    /// SIGINT or SIGTERM.
    Terminated,
    /// The world ended the mission early and told its agents to leave (it says why).
    Aborted,
}

/// What a process needs to open ports later.
struct Opener {
    env: MissionEnv,
    params: Params,
}

/// Faults an agent plays on itself (the launcher's `crash` and `silence`), and the misbehaving
/// fixtures of the tests. The default behaves.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Behaviour {
    /// Abort (SIGABRT) on receiving the observation of this tick.
    pub crash_at: Vec<u32>,
    /// Answer nothing from the first tick to the second (excluded), then carry on.
    pub silence: Vec<(u32, u32)>,
    /// Join, then never read or answer anything again (until killed).
    pub hang_after_join: bool,
    /// Join, then exit at once without leaving (as a process killed right after its JOIN).
    pub exit_after_join: bool,
    /// Do not leave on SIGTERM (only SIGKILL ends it, or the end of the mission).
    pub ignore_sigterm: bool,
}

/// How often an idle agent checks that its world's process is alive.
const WORLD_CHECK: Duration = Duration::from_millis(250);

/// How long a port opened late (the service exists) may take to open.
const LATE_OPEN: Duration = Duration::from_secs(2);

/// A hunter's ports to one gatherer: its request/response client and a notifier of its event.
struct GathererLink {
    client: RrClient,
    notifier: Notifier<S>,
    _service: services::Rr,
}

/// The ports of a hunter that talks to gatherers. Links to gatherers are opened the first time
/// the hunter negotiates with each: most hunters talk to few gatherers, and opening every pair
/// at start-up grows with hunters x gatherers (a minute for 192 agents).
struct HunterPorts {
    ready_sub: Sub<ReadinessWire>,
    links: Vec<Option<GathererLink>>,
}

impl HunterPorts {
    fn link(&mut self, node: &Node<S>, o: &Opener, j: u32) -> Result<&GathererLink, IpcError> {
        let slot = self
            .links
            .get_mut(j as usize)
            .ok_or(IpcError::NoGatherer(j))?;
        if slot.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            let rr = services::open_gatherer(node, &o.env, j, deadline)?;
            let client = rr
                .client_builder()
                .create()
                .map_err(|e| IpcError::iox("client", e))?;
            let gs =
                slots::slot(&o.params, AgentId::gatherer(j)).expect("a gatherer of the mission");
            let notifier = services::notifier(node, &o.env, &format!("ev/{gs}"), deadline)?;
            *slot = Some(GathererLink {
                client,
                notifier,
                _service: rr,
            });
        }
        Ok(slot.as_ref().expect("just opened"))
    }
}

/// The ports of a gatherer.
struct GathererPorts {
    ready_pub: Pub<ReadinessWire>,
    server: RrServer,
    /// Notifiers of hunters' `ev/<slot>`, by hunter index, opened when first needed.
    hunter_notifiers: Vec<Option<Notifier<S>>>,
}

impl GathererPorts {
    fn wake_hunter(&mut self, node: &Node<S>, o: &Opener, i: u32) {
        let Some(slot) = self.hunter_notifiers.get_mut(i as usize) else {
            return;
        };
        if slot.is_none() {
            let deadline = Instant::now() + LATE_OPEN;
            *slot = services::notifier(node, &o.env, &format!("ev/{i}"), deadline).ok();
        }
        if let Some(n) = slot {
            let _ = n.notify();
        }
    }
}

/// One agent process.
pub struct AgentProcess {
    me: AgentId,
    slot: u32,
    mission: u64,
    opener: Opener,
    agents: Vec<AgentId>,
    agent: Agent,
    world_timeout: Duration,
    reply_deadline: Duration,
    /// `runtime.fuse_phases` (see `world::IpcWorld`).
    fuse: bool,
    phase_sub: Sub<Phase>,
    obs_sub: Sub<[ObservationWire]>,
    board_sub: Sub<[BoardItem]>,
    up_pub: Pub<ToWorld>,
    world_notifier: Notifier<S>,
    listener: Listener<S>,
    hunter: Option<HunterPorts>,
    gatherer: Option<GathererPorts>,
    refused: u32,
    /// Requests to gatherers that got no answer before the deadline (told with each step).
    unanswered: u32,
    /// The world's process, from the mission file.
    world: ProcId,
    /// Said once that the world is silent but alive.
    said_waiting: bool,
    /// The node each slot joined from, as the world last published it in `obs` (0: none).
    nodes: Vec<u128>,
    last_heard: Instant,
    last_world_check: Instant,
    mission_name: String,
    /// False once the world's observation says it gave up on this agent, until it is taken in
    /// again: meanwhile the agent answers nothing.
    member: bool,
    behaviour: Behaviour,
    grid: Arc<hgmp_model::grid::Grid>,
    discs: Arc<Discs>,
    // Declared last: dropped after the ports.
    _factories: Vec<Box<dyn std::any::Any>>,
    node: Node<S>,
}

impl AgentProcess {
    /// Find the mission, open its services and create this agent's ports.
    pub fn join(mission: &str, me: AgentId, join_timeout: Duration) -> Result<Self, IpcError> {
        let env = MissionEnv::new(mission)?;
        let file = env.read_mission(join_timeout)?;
        let m = file.mission()?;
        let params = m.params;
        let slot = slots::slot(&params, me).ok_or_else(|| IpcError::NotAnAgent {
            agent: me,
            mission: mission.to_string(),
        })?;
        let agents = slots::agents(&params);
        let grid = Arc::new(hgmp_model::world::build_grid(&params)?);
        let discs = Arc::new(Discs::new(&params));
        let agent = Agent::new(me, &params, grid.clone(), discs.clone());
        let deadline = Instant::now() + join_timeout;
        let node = services::node(&env, &format!("{}-{}", me.role.name(), me.index))?;
        let port =
            |what: &str, e: &dyn std::fmt::Debug| IpcError::iox(format!("{me} port {what}"), e);
        let phase = services::open_pubsub::<Phase>(&node, &env, "phase", deadline)?;
        let obs = services::open_slices::<ObservationWire>(&node, &env, "obs", deadline)?;
        let board = services::open_slices::<BoardItem>(&node, &env, "board", deadline)?;
        let up = services::open_pubsub::<ToWorld>(&node, &env, "up", deadline)?;
        let phase_sub = phase
            .subscriber_builder()
            .create()
            .map_err(|e| port("phase", &e))?;
        let obs_sub = obs
            .subscriber_builder()
            .create()
            .map_err(|e| port("obs", &e))?;
        let board_sub = board
            .subscriber_builder()
            .create()
            .map_err(|e| port("board", &e))?;
        let up_pub = up
            .publisher_builder()
            .create()
            .map_err(|e| port("up", &e))?;
        let world_notifier = services::notifier(&node, &env, "ev/world", deadline)?;
        let listener = services::listener(&node, &env, &format!("ev/{slot}"), deadline)?;
        let mut factories: Vec<Box<dyn std::any::Any>> = vec![
            Box::new(phase),
            Box::new(obs),
            Box::new(board),
            Box::new(up),
        ];
        let hunters: Vec<u32> = agents
            .iter()
            .filter(|a| a.role == Role::Hunter)
            .map(|a| a.index)
            .collect();
        let gatherers: Vec<u32> = agents
            .iter()
            .filter(|a| a.role == Role::Gatherer)
            .map(|a| a.index)
            .collect();
        let mut hunter = None;
        let mut gatherer = None;
        match me.role {
            Role::Hunter => {
                let ready = services::open_pubsub::<ReadinessWire>(&node, &env, "ready", deadline)?;
                let ready_sub = ready
                    .subscriber_builder()
                    .create()
                    .map_err(|e| port("ready", &e))?;
                factories.push(Box::new(ready));
                hunter = Some(HunterPorts {
                    ready_sub,
                    links: gatherers.iter().map(|_| None).collect(),
                });
            }
            Role::Gatherer => {
                let ready = services::open_pubsub::<ReadinessWire>(&node, &env, "ready", deadline)?;
                let ready_pub = ready
                    .publisher_builder()
                    .create()
                    .map_err(|e| port("ready", &e))?;
                factories.push(Box::new(ready));
                let rr = services::open_gatherer(&node, &env, me.index, deadline)?;
                let server = rr
                    .server_builder()
                    .create()
                    .map_err(|e| port("server", &e))?;
                factories.push(Box::new(rr));
                gatherer = Some(GathererPorts {
                    ready_pub,
                    server,
                    hunter_notifiers: hunters.iter().map(|_| None).collect(),
                });
            }
            Role::Generalist => {}
        }
        let rt = m.runtime;
        let mut proc = AgentProcess {
            me,
            slot,
            mission: env.id,
            opener: Opener {
                env: env.clone(),
                params,
            },
            agents,
            agent,
            world_timeout: Duration::from_millis(rt.world_timeout_ms),
            reply_deadline: Duration::from_millis(rt.phase_deadline_ms),
            fuse: rt.fuse_phases,
            phase_sub,
            obs_sub,
            board_sub,
            up_pub,
            world_notifier,
            listener,
            hunter,
            gatherer,
            refused: 0,
            unanswered: 0,
            world: file.world(),
            said_waiting: false,
            nodes: Vec::new(),
            last_heard: Instant::now(),
            last_world_check: Instant::now(),
            mission_name: mission.to_string(),
            member: true,
            behaviour: Behaviour::default(),
            grid,
            discs,
            _factories: factories,
            node,
        };
        proc.send_join()?;
        info!(agent = %me, slot, "joined mission {mission}");
        Ok(proc)
    }

    /// Play `behaviour` (faults injected into this process, test fixtures).
    pub fn with_behaviour(mut self, behaviour: Behaviour) -> Self {
        self.behaviour = behaviour;
        self
    }

    fn send_join(&mut self) -> Result<(), IpcError> {
        let mut j = ToWorld::new(self.header(0, agent_to_world::kind::JOIN));
        j.pid_or_phase = std::process::id();
        j.role = convert::role_to_wire(self.me.role);
        j.index = self.me.index;
        self.send(j)
    }

    /// The world gave up on this agent (it was dead to it, or silent): start afresh, as a
    /// restarted process would, and ask to be taken in again.
    fn start_afresh(&mut self, tick: u32) -> Result<(), IpcError> {
        if self.member {
            warn!(agent = %self.me, tick, "the world gave up on this agent: joining again with a fresh state");
            self.agent = Agent::new(
                self.me,
                &self.opener.params,
                self.grid.clone(),
                self.discs.clone(),
            );
            self.member = false;
        }
        self.send_join()
    }

    /// Whether a fault silences this agent in `tick`.
    fn silent(&self, tick: u32) -> bool {
        self.behaviour
            .silence
            .iter()
            .any(|&(from, to)| (from..to).contains(&tick))
    }

    /// Whether the world is alive: its process (from the mission file) runs, or stopped, or
    /// a live node named `world` is in the mission. An agent never leaves a world that is
    /// alive, whatever the world waits for (the other agents' joins, a restarted agent, a
    /// SIGSTOP): it leaves when both say it is gone.
    fn world_alive(&self) -> bool {
        if self.world.alive() {
            return true;
        }
        let mut alive = false;
        let _ = Node::<S>::list(self.node.config(), |state| {
            if let iceoryx2::node::NodeState::Alive(v) = &state
                && iceoryx2::node::NodeView::details(v)
                    .as_ref()
                    .is_some_and(|d| d.name().as_str() == "world")
            {
                alive = true;
                return CallbackProgression::Stop;
            }
            CallbackProgression::Continue
        });
        alive
    }

    fn header(&self, tick: u32, kind: u16) -> Header {
        Header::new(self.mission, tick, self.slot, kind)
    }

    fn send(&mut self, m: ToWorld) -> Result<(), IpcError> {
        self.up_pub
            .send_copy(m)
            .map_err(|e| IpcError::iox("sending to the world", e))?;
        let _ = self.world_notifier.notify();
        Ok(())
    }

    fn done(&mut self, tick: u32, p: u32) -> Result<(), IpcError> {
        let mut m = ToWorld::new(self.header(tick, agent_to_world::kind::DONE));
        m.pid_or_phase = p;
        self.send(m)
    }

    /// React to the world until it finishes the mission.
    pub fn run(mut self) -> Result<Exit, IpcError> {
        if self.behaviour.exit_after_join {
            warn!(agent = %self.me, "fixture: exiting right after the join");
            std::process::exit(9);
        }
        if self.behaviour.hang_after_join {
            warn!(agent = %self.me, "fixture: hanging after the join");
            loop {
                std::thread::sleep(Duration::from_secs(3600));
            }
        }
        loop {
            let mut busy = self.serve_requests()?;
            while let Some(s) = self
                .phase_sub
                .receive()
                .map_err(|e| IpcError::iox("receiving a phase", e))?
            {
                busy = true;
                self.last_heard = Instant::now();
                let p = *s.payload();
                drop(s);
                if services::termination_requested(&self.node) && !self.behaviour.ignore_sigterm {
                    return Ok(Exit::Terminated);
                }
                if let Err(e) = convert::check(
                    &p.header,
                    Expect {
                        mission: self.mission,
                        kind: world_to_agent::kind::PHASE,
                        tick: None,
                    },
                ) {
                    warn!("refused a phase message: {e}");
                    self.refused += 1;
                    continue;
                }
                let tick = p.header.tick;
                let gated = matches!(
                    p.phase,
                    phase::OBSERVE
                        | phase::ANNOUNCE
                        | phase::READY
                        | phase::NEGOTIATE
                        | phase::MOVE
                );
                if gated && p.phase == phase::OBSERVE && self.behaviour.crash_at.contains(&tick) {
                    warn!(agent = %self.me, tick, "fault: crash (abort)");
                    std::process::abort();
                }
                if gated && (self.silent(tick) || (!self.member && p.phase != phase::OBSERVE)) {
                    continue;
                }
                match p.phase {
                    phase::START => debug!("mission starts"),
                    phase::OBSERVE => self.observe(p)?,
                    phase::ANNOUNCE => self.announce(p.header.tick)?,
                    phase::READY => self.ready(p)?,
                    phase::NEGOTIATE => self.negotiate(p.header.tick)?,
                    phase::MOVE => self.step(p.header.tick)?,
                    phase::FINISH => {
                        info!(agent = %self.me, refused = self.refused, "mission finished");
                        return Ok(Exit::Finished);
                    }
                    phase::ABORT => {
                        info!(agent = %self.me, "the world ended the mission: leaving");
                        return Ok(Exit::Aborted);
                    }
                    other => {
                        warn!(phase = other, "unknown phase");
                        self.refused += 1;
                    }
                }
            }
            if busy {
                continue;
            }
            // Quiet for a while: is the world still there? (A few microseconds, only when idle;
            // a dead world is seen within about WORLD_CHECK.)
            if self.last_heard.elapsed() > WORLD_CHECK
                && self.last_world_check.elapsed() > WORLD_CHECK
            {
                self.last_world_check = Instant::now();
                if !self.world_alive() {
                    return Err(IpcError::WorldGone(self.mission_name.clone()));
                }
                if self.last_heard.elapsed() > self.world_timeout && !self.said_waiting {
                    self.said_waiting = true;
                    info!(
                        agent = %self.me,
                        pid = self.world.pid,
                        "no word from the world for {} ms; its process is alive: waiting",
                        self.last_heard.elapsed().as_millis()
                    );
                }
            }
            services::block(&self.listener, Duration::from_millis(100))?;
            if services::termination_requested(&self.node) && !self.behaviour.ignore_sigterm {
                return Ok(Exit::Terminated);
            }
        }
    }

    fn observe(&mut self, p: Phase) -> Result<(), IpcError> {
        let tick = p.header.tick;
        let mut mine = None;
        let mut recovered = Vec::new();
        while let Some(s) = self
            .obs_sub
            .receive()
            .map_err(|e| IpcError::iox("receiving observations", e))?
        {
            let items = s.payload();
            if items.len() != p.items as usize {
                continue;
            }
            if let Some(w) = items.get(self.slot as usize) {
                let ok = convert::check(
                    &w.header,
                    Expect {
                        mission: self.mission,
                        kind: world_to_agent::kind::OBSERVATION,
                        tick: Some(tick),
                    },
                )
                .is_ok()
                    && w.agent == self.slot;
                if ok {
                    mine = Some(*w);
                    if items.len() == self.agents.len() {
                        self.nodes = items
                            .iter()
                            .map(|w| convert::node_from_wire(w.node))
                            .collect();
                    }
                }
            }
            // After the agents' own: tasks handed back to a gatherer that rejoined.
            recovered.clear();
            for w in items.iter().skip(self.agents.len()) {
                let ok = convert::check(
                    &w.header,
                    Expect {
                        mission: self.mission,
                        kind: world_to_agent::kind::RECOVERED,
                        tick: Some(tick),
                    },
                )
                .is_ok();
                if !ok {
                    self.refused += 1;
                } else if w.agent == self.slot {
                    match convert::recovered_from_wire(w) {
                        Ok(r) => recovered.push(r),
                        Err(e) => {
                            warn!(tick, "refused a recovered task: {e}");
                            self.refused += 1;
                        }
                    }
                }
            }
        }
        match mine {
            Some(w) if w.status == world_to_agent::status::LOST => {
                return self.start_afresh(tick);
            }
            Some(_) if !self.member => {
                info!(agent = %self.me, tick, recovered = recovered.len(), "taken in again");
                self.member = true;
            }
            _ => {}
        }
        match mine.map(|w| convert::observation_from_wire(&w)) {
            Some(Ok(mut obs)) => {
                obs.recovered = recovered;
                if self.agent.observe(&obs).is_err() {
                    self.refused += 1;
                }
            }
            Some(Err(e)) => {
                warn!(tick, "refused an observation: {e}");
                self.refused += 1;
            }
            None => {
                warn!(tick, "no observation for this tick");
                self.refused += 1;
            }
        }
        if self.fuse {
            // Phase 2 needs nothing but this agent's own observation.
            self.announce(tick)
        } else {
            self.done(tick, phase::OBSERVE)
        }
    }

    fn announce(&mut self, tick: u32) -> Result<(), IpcError> {
        let two = self.agent.announce(tick);
        let m = convert::announce_to_wire(
            self.header(tick, agent_to_world::kind::ANNOUNCE),
            &two.share,
            two.announcement.as_ref(),
            two.drop.as_ref(),
        );
        self.send(m)
    }

    fn ready(&mut self, p: Phase) -> Result<(), IpcError> {
        let tick = p.header.tick;
        let mut board: Vec<Announcement> = Vec::new();
        let mut shares: Vec<MapShare> = Vec::new();
        while let Some(s) = self
            .board_sub
            .receive()
            .map_err(|e| IpcError::iox("receiving the board", e))?
        {
            let items = s.payload();
            if items.len() != p.items as usize {
                continue;
            }
            board.clear();
            shares.clear();
            for w in items.iter() {
                if convert::check(
                    &w.header,
                    Expect {
                        mission: self.mission,
                        kind: world_to_agent::kind::BOARD,
                        tick: Some(tick),
                    },
                )
                .is_err()
                {
                    self.refused += 1;
                    continue;
                }
                let agents = &self.agents;
                match convert::item_from_wire(w, |slot| agents.get(slot as usize).copied()) {
                    Ok(Board::Announcement(a)) => board.push(a),
                    Ok(Board::Share(_, s)) => shares.push(s),
                    Err(e) => {
                        warn!(tick, "refused a board item: {e}");
                        self.refused += 1;
                    }
                }
            }
        }
        let sent = match self.agent.ready(tick, &board, &shares) {
            Some(r) => {
                self.send_readiness(tick, r)?;
                true
            }
            None => false,
        };
        if self.fuse {
            // The step this agent takes if nobody negotiates this tick (then the world skips
            // phases 4 and 5); otherwise it is asked again in phase 5.
            let s = self.agent.step(tick);
            let mut m = convert::step_to_wire(self.header(tick, agent_to_world::kind::STEP), &s);
            m.readiness_sent = sent as u32;
            m.refused = self.refused;
            m.unanswered = self.unanswered;
            self.send(m)
        } else {
            self.done(tick, phase::READY)
        }
    }

    fn send_readiness(&mut self, tick: u32, r: Readiness) -> Result<(), IpcError> {
        let h = self.header(tick, gatherer_to_hunter::kind::READINESS);
        let Some(g) = self.gatherer.as_mut() else {
            return Ok(());
        };
        g.ready_pub
            .send_copy(convert::readiness_to_wire(h, &r))
            .map_err(|e| IpcError::iox("sending readiness", e))?;
        g.wake_hunter(&self.node, &self.opener, r.hunter);
        Ok(())
    }

    fn negotiate(&mut self, tick: u32) -> Result<(), IpcError> {
        let (Agent::Hunter(h), Some(ports)) = (&mut self.agent, self.hunter.as_mut()) else {
            // Gatherers answer requests as they come; generalists do not negotiate.
            return Ok(());
        };
        let mut readiness = Vec::new();
        while let Some(s) = ports
            .ready_sub
            .receive()
            .map_err(|e| IpcError::iox("receiving readiness", e))?
        {
            let w = *s.payload();
            let node = s.header().node_id().value();
            let ok = convert::check(
                &w.header,
                Expect {
                    mission: self.mission,
                    kind: gatherer_to_hunter::kind::READINESS,
                    tick: Some(tick),
                },
            )
            .is_ok();
            if !ok {
                self.refused += 1;
                continue;
            }
            if w.hunter != h.id() {
                continue;
            }
            // The sender must be the gatherer it names, publishing from the node it joined from.
            let from = slots::slot(&self.opener.params, AgentId::gatherer(w.gatherer));
            if from != Some(w.header.sender) || !joined_from(&self.nodes, w.header.sender, node) {
                self.refused += 1;
                continue;
            }
            readiness.push(convert::readiness_from_wire(&w));
        }
        let mut peers = IpcPeers {
            mission: self.mission,
            slot: self.slot,
            tick,
            ports,
            node: &self.node,
            opener: &self.opener,
            listener: &self.listener,
            deadline: self.reply_deadline,
            refused: 0,
            unanswered: 0,
        };
        let (report, refused) = host::negotiate(h, &mut readiness, &mut peers);
        self.refused += refused + peers.refused;
        self.unanswered += peers.unanswered;
        let m = match report {
            Some(r) => convert::report_to_wire(self.header(tick, agent_to_world::kind::REPORT), &r),
            None => {
                let mut m = ToWorld::new(self.header(tick, agent_to_world::kind::DONE));
                m.pid_or_phase = phase::NEGOTIATE;
                m
            }
        };
        self.send(m)
    }

    fn step(&mut self, tick: u32) -> Result<(), IpcError> {
        if let Agent::Gatherer(g) = &mut self.agent {
            g.end_negotiation();
        }
        let s = self.agent.step(tick);
        let mut m = convert::step_to_wire(self.header(tick, agent_to_world::kind::STEP), &s);
        m.refused = self.refused;
        m.unanswered = self.unanswered;
        self.send(m)
    }

    /// A gatherer answers every pending request; true if there was one.
    fn serve_requests(&mut self) -> Result<bool, IpcError> {
        let (Agent::Gatherer(g), Some(ports)) = (&mut self.agent, self.gatherer.as_mut()) else {
            return Ok(false);
        };
        let mut any = false;
        // At most this many at a time, so that a flood of requests cannot keep the gatherer
        // from the world's phases (the caller comes back while there are more).
        let mut budget = 64;
        while budget > 0
            && let Some(active) = ports
                .server
                .receive()
                .map_err(|e| IpcError::iox("receiving a request", e))?
        {
            budget -= 1;
            any = true;
            let w = *active.payload();
            let node = active.header().node_id().value();
            let ok = convert::check(
                &w.header,
                Expect {
                    mission: self.mission,
                    kind: hunter_to_gatherer::kind::REQUEST,
                    tick: None,
                },
            )
            .is_ok()
                && slots::slot(&self.opener.params, AgentId::hunter(w.hunter))
                    == Some(w.header.sender)
                // ... from the node that hunter joined from: nobody speaks for another agent.
                && joined_from(&self.nodes, w.header.sender, node);
            let resp: Option<GathererResponse> = if ok {
                match convert::request_from_wire(&w) {
                    Ok(req) => g.handle_request(w.hunter, req).ok(),
                    Err(_) => None,
                }
            } else {
                None
            };
            if resp.is_none() {
                self.refused += 1;
            }
            let h = Header::new(
                self.mission,
                w.header.tick,
                self.slot,
                gatherer_to_hunter::kind::RESPONSE,
            );
            let wire = convert::response_to_wire(h, w.hunter, resp.as_ref());
            // A client that went away (or a flood of them) is no reason for a gatherer to stop.
            if let Err(e) = active.send_copy(wire) {
                debug!("cannot answer a request: {e:?}");
            }
            drop(active);
            if ok {
                ports.wake_hunter(&self.node, &self.opener, w.hunter);
            }
        }
        Ok(any)
    }
}

/// Whether `node` is the node the agent of `slot` joined from (as the world said in `obs`).
fn joined_from(nodes: &[u128], slot: u32, node: u128) -> bool {
    nodes
        .get(slot as usize)
        .is_some_and(|&n| n != 0 && n == node)
}

/// A hunter's requests to gatherers over request/response, each with a deadline.
struct IpcPeers<'a> {
    mission: u64,
    slot: u32,
    tick: u32,
    ports: &'a mut HunterPorts,
    node: &'a Node<S>,
    opener: &'a Opener,
    listener: &'a Listener<S>,
    deadline: Duration,
    refused: u32,
    /// Requests that got no answer (the gatherer could not be reached, or was too slow).
    unanswered: u32,
}

impl Peers for IpcPeers<'_> {
    fn request(
        &mut self,
        gatherer: u32,
        from_hunter: u32,
        req: HunterRequest,
    ) -> Option<GathererResponse> {
        let link = match self.ports.link(self.node, self.opener, gatherer) {
            Ok(l) => l,
            Err(e) => {
                warn!(gatherer, "cannot reach the gatherer: {e}");
                self.unanswered += 1;
                return None;
            }
        };
        let h = Header::new(
            self.mission,
            self.tick,
            self.slot,
            hunter_to_gatherer::kind::REQUEST,
        );
        let Ok(pending) = link
            .client
            .send_copy(convert::request_to_wire(h, from_hunter, &req))
        else {
            self.unanswered += 1;
            return None;
        };
        let _ = link.notifier.notify();
        let end = Instant::now() + self.deadline;
        loop {
            match pending.receive() {
                Ok(Some(r)) => {
                    let w = *r.payload();
                    let ok = convert::check(
                        &w.header,
                        Expect {
                            mission: self.mission,
                            kind: gatherer_to_hunter::kind::RESPONSE,
                            tick: Some(self.tick),
                        },
                    )
                    .is_ok()
                        && w.hunter == from_hunter;
                    if !ok {
                        self.refused += 1;
                        return None;
                    }
                    return match convert::response_from_wire(&w) {
                        Ok(resp) => resp,
                        Err(_) => {
                            self.refused += 1;
                            None
                        }
                    };
                }
                Ok(None) => {}
                Err(_) => {
                    self.unanswered += 1;
                    return None;
                }
            }
            let now = Instant::now();
            if now >= end {
                warn!(gatherer, tick = self.tick, "no answer before the deadline");
                self.unanswered += 1;
                return None;
            }
            let _ = services::block(self.listener, (end - now).min(Duration::from_millis(100)));
        }
    }
}
