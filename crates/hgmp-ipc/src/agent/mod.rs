//! An agent process: one hunter, gatherer or generalist. It reads the mission file its world
//! wrote, opens the world's services, joins, and then reacts to the world's phase signals by
//! running `hgmp_engine::host` for itself, exactly as the in-process transport does for every
//! agent. A gatherer also answers hunters' requests whenever they come.
//!
//! - this file: the process (join, the loop over the world's phases, leaving);
//! - `ports.rs`: the ports it opens and those it opens late (links to gatherers);
//! - `phases.rs`: what it does in each phase;
//! - `gatherer.rs`: a gatherer's answering of requests; `peers.rs`: a hunter's requests.

mod gatherer;
mod peers;
mod phases;
mod ports;

pub use gatherer::{REQUEST_BUDGET, Served, answer_request, serve_requests};
pub use peers::{Answer, read_response, request_over};
pub use ports::GathererLink;

use crate::error::IpcError;
use crate::timings::Timings;
use hgmp_engine::alloc::Registry;
use hgmp_engine::host::Agent;
use hgmp_model::explore::Discs;
use hgmp_model::messages::AgentId;
use hgmp_model::sharing::Sharing;
use hgmp_proto::agent_to_world::{self, ToWorld};
use hgmp_proto::convert;
use hgmp_proto::header::Header;
use hgmp_proto::world_to_agent::{self, Phase, phase};
use hgmp_shm::{MissionEnv, ProcId, S};
use iceoryx2::prelude::*;
use ports::{Opener, Ports};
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

/// Faults an agent plays on itself (the fault plan's crashes and absences), and the
/// misbehaving fixtures of the tests. The default behaves.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Behaviour {
    /// Abort (SIGABRT) on receiving the observation of this tick.
    pub crash_at: Vec<u32>,
    /// Absent from the first tick to the second (excluded): take no part in the phases of
    /// those ticks (a `silence`, or a `stop`: after its SIGCONT the phases it missed are
    /// passed over), then carry on with its state.
    pub silence: Vec<(u32, u32)>,
    /// Join, then never read or answer anything again (until killed).
    pub hang_after_join: bool,
    /// Join, then exit at once without leaving (as a process killed right after its JOIN).
    pub exit_after_join: bool,
    /// Do not leave on SIGTERM (only SIGKILL ends it, or the end of the mission).
    pub ignore_sigterm: bool,
    /// A gatherer: SIGKILL itself when a request comes after it answered this many in one
    /// tick (an outside kill in the middle of a negotiation, at a point a test can name).
    pub crash_after_answers: Option<u32>,
}

/// How often an idle agent checks that its world's process is alive.
const WORLD_CHECK: Duration = Duration::from_millis(250);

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
    refused: u32,
    /// Requests to gatherers that got no answer before the deadline (told with each step).
    unanswered: u32,
    /// The world's process, from the mission file.
    world: ProcId,
    /// Said once that the world is silent but alive.
    said_waiting: bool,
    /// The node each slot joined from, as the world last published it in `obs` (0: none).
    nodes: phases::Nodes,
    /// A hunter's: by gatherer index, whether this tick's observation counts it out (absent
    /// or lost): such a gatherer is asked nothing.
    gatherers_away: Vec<bool>,
    last_heard: Instant,
    last_world_check: Instant,
    mission_name: String,
    /// True once the world's observation names this process for the agent's slot; false again
    /// once it says it gave up on the agent, until it is taken in again: meanwhile the agent
    /// answers nothing (a process whose JOIN was refused never speaks for the slot).
    member: bool,
    /// It was a member before (a later admission is a return).
    was_member: bool,
    /// The tick from which this agent's state takes part (its last admission): messages sent
    /// to it before are its predecessor's, which a fresh state never hears (in-process, the
    /// lost agent's state goes with them).
    member_since: u32,
    /// The tick in which this agent last took part in a negotiation: a hunter that held
    /// readiness in phase 4, a gatherer that sent it in phase 3. With `phase::INVOLVED` only
    /// these act in phases 4 and 5 of that tick.
    involved_in: Option<u32>,
    behaviour: Behaviour,
    /// The requests this (gatherer) process answered in this tick so far.
    answers: u32,
    /// `--timings` (the mission file says so): this process's book, left for the world.
    timings: Timings,
    /// The last board read (phase 3), kept for its buffers: 500 agents' board is hundreds of
    /// announcements and shares, regrown item by item every tick otherwise.
    board: phases::BoardRead,
    grid: Arc<hgmp_model::grid::Grid>,
    discs: Arc<Discs>,
    /// What this process shares with its agent (the world's frontier field, if it has one).
    sharing: Sharing,
    /// The allocators this executable knows (a restarted agent is built from it again).
    registry: Registry,
    // Declared last: the ports (and their services) are dropped before the node.
    ports: Ports,
    node: Node<S>,
}

impl AgentProcess {
    /// Find the mission (under `$HGMP_RUNTIME_DIR`), open its services and create this agent's
    /// ports.
    pub fn join(mission: &str, me: AgentId, join_timeout: Duration) -> Result<Self, IpcError> {
        Self::join_env(MissionEnv::new(mission)?, me, join_timeout)
    }

    /// As [`Self::join`], with the allocators of `registry` (an executable that registered a
    /// user's allocator).
    pub fn join_with(
        mission: &str,
        me: AgentId,
        join_timeout: Duration,
        registry: &Registry,
    ) -> Result<Self, IpcError> {
        Self::join_env_with(MissionEnv::new(mission)?, me, join_timeout, registry)
    }

    /// As [`Self::join`], for the mission `env` (a test's own runtime root: several agents,
    /// each with its own node, may join from threads of one process).
    pub fn join_env(
        env: MissionEnv,
        me: AgentId,
        join_timeout: Duration,
    ) -> Result<Self, IpcError> {
        Self::join_env_with(env, me, join_timeout, &Registry::built_in())
    }

    /// As [`Self::join_env`], with the allocators of `registry`.
    pub fn join_env_with(
        env: MissionEnv,
        me: AgentId,
        join_timeout: Duration,
        registry: &Registry,
    ) -> Result<Self, IpcError> {
        let file = env.read_mission(join_timeout)?;
        let m = file.mission()?;
        let params = m.params;
        let slot = params.slot_of(me).ok_or_else(|| IpcError::NotAnAgent {
            agent: me,
            mission: env.name.clone(),
        })?;
        let agents = params.agents();
        let grid = Arc::new(hgmp_model::world::build_grid(&params)?);
        // The world's frontier field of the team's map, if it publishes one (`hgmp_shm::FieldWriter`):
        // only a shortcut, so a file that is not one costs the shortcut, not the join.
        let sharing = match hgmp_shm::FieldReader::open(&env) {
            Ok(Some(f)) => Sharing::new().with_field(Arc::new(f)),
            Ok(None) => Sharing::new(),
            Err(e) => {
                warn!(agent = %me, "no shared frontier field: {e}");
                Sharing::new()
            }
        };
        let discs = Arc::new(Discs::new(&params));
        registry
            .check(&params)
            .map_err(|e| IpcError::Engine(e.into()))?;
        let agent = Agent::hosted_in(me, &params, grid.clone(), discs.clone(), &sharing, registry);
        let deadline = Instant::now() + join_timeout;
        let node = hgmp_shm::node(&env, &hgmp_shm::agent_node_name(me))?;
        let ports = Ports::open(&node, &env, &params, me, slot, deadline)?;
        let rt = m.runtime;
        let mut proc = AgentProcess {
            me,
            slot,
            mission: env.id,
            mission_name: env.name.clone(),
            opener: Opener { env, params },
            agents,
            agent,
            world_timeout: Duration::from_millis(rt.world_timeout_ms),
            // Half the phase's: a hunter that waited in vain for a gatherer (dead, and gone
            // from the node list before the hunter looked its process up) still reports its
            // phase in time, naming the silence.
            reply_deadline: Duration::from_millis(rt.phase_deadline_ms.div_ceil(2)),
            fuse: rt.fuse_phases,
            refused: 0,
            unanswered: 0,
            world: file.world(),
            said_waiting: false,
            nodes: phases::Nodes::default(),
            gatherers_away: Vec::new(),
            last_heard: Instant::now(),
            last_world_check: Instant::now(),
            member: false,
            was_member: false,
            member_since: 0,
            involved_in: None,
            behaviour: Behaviour::default(),
            answers: 0,
            timings: Timings::new(file.timings),
            board: phases::BoardRead::default(),
            grid,
            discs,
            sharing,
            registry: registry.clone(),
            ports,
            node,
        };
        proc.send_join()?;
        info!(agent = %me, slot, "joined mission {}", proc.mission_name);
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
            self.agent = Agent::hosted_in(
                self.me,
                &self.opener.params,
                self.grid.clone(),
                self.discs.clone(),
                &self.sharing,
                &self.registry,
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
        self.world.alive() || hgmp_shm::named_alive(self.node.config(), hgmp_shm::WORLD)
    }

    /// `--timings`: leave this process's book for the world.
    fn leave_timings(&self) {
        if self.timings.is_on() {
            let book = self.timings.take();
            crate::timings::leave_book(&self.opener.env.dir, self.slot, &book);
        }
    }

    fn header(&self, tick: u32, kind: u16) -> Header {
        Header::new(self.mission, tick, self.slot, kind).sent_at(self.timings.stamp())
    }

    fn send(&mut self, m: ToWorld) -> Result<(), IpcError> {
        self.ports
            .up_pub
            .send_copy(m)
            .map_err(|e| IpcError::iox("sending to the world", e))?;
        self.ports.world_bell.ring();
        Ok(())
    }

    fn done(&mut self, tick: u32, p: u32) -> Result<(), IpcError> {
        let mut m = ToWorld::new(self.header(tick, agent_to_world::kind::DONE));
        m.pid_or_phase = p;
        self.send(m)
    }

    /// React to the world until it finishes the mission.
    pub fn run(mut self) -> Result<Exit, IpcError> {
        self.fixtures_after_join();
        loop {
            let mut busy = self.serve_requests()?;
            while let Some(s) = self
                .ports
                .phase_sub
                .receive()
                .map_err(|e| IpcError::iox("receiving a phase", e))?
            {
                busy = true;
                self.last_heard = Instant::now();
                let p = *s.payload();
                drop(s);
                if hgmp_shm::termination_requested(&self.node) && !self.behaviour.ignore_sigterm {
                    return Ok(Exit::Terminated);
                }
                if let Some(exit) = self.on_phase(p)? {
                    return Ok(exit);
                }
            }
            if busy {
                self.ports.waiter.busy();
                continue;
            }
            self.check_world()?;
            self.ports.waiter.idle(Duration::from_millis(100));
            if hgmp_shm::termination_requested(&self.node) && !self.behaviour.ignore_sigterm {
                return Ok(Exit::Terminated);
            }
        }
    }

    /// The test fixtures that leave right after the join: by exiting, or by hanging.
    fn fixtures_after_join(&self) {
        if self.behaviour.exit_after_join {
            // Long enough for the world to take the JOIN in, short of any deadline.
            std::thread::sleep(Duration::from_millis(200));
            warn!(agent = %self.me, "fixture: exiting right after the join");
            std::process::exit(9);
        }
        if self.behaviour.hang_after_join {
            warn!(agent = %self.me, "fixture: hanging after the join");
            loop {
                std::thread::sleep(Duration::from_secs(3600));
            }
        }
    }

    /// One phase signal of the world: this agent's part of the phase, or its end (`Some`).
    fn on_phase(&mut self, p: Phase) -> Result<Option<Exit>, IpcError> {
        if let Err(e) = convert::check(
            &p.header,
            convert::Expect {
                mission: self.mission,
                kind: world_to_agent::kind::PHASE,
                tick: None,
            },
        ) {
            warn!("refused a phase message: {e}");
            self.refused += 1;
            return Ok(None);
        }
        self.timings.handled("phase_signal", p.header.sent_ns);
        let tick = p.header.tick;
        let gated = matches!(
            p.phase,
            phase::OBSERVE | phase::ANNOUNCE | phase::READY | phase::NEGOTIATE | phase::MOVE
        );
        if p.phase == phase::OBSERVE {
            self.answers = 0;
        }
        if gated && p.phase == phase::OBSERVE && self.behaviour.crash_at.contains(&tick) {
            warn!(agent = %self.me, tick, "fault: crash (abort)");
            std::process::abort();
        }
        if gated && (self.silent(tick) || (!self.member && p.phase != phase::OBSERVE)) {
            return Ok(None);
        }
        match p.phase {
            phase::START => debug!("mission starts"),
            phase::OBSERVE => self.observe(p)?,
            phase::ANNOUNCE => self.announce(p.header.tick)?,
            phase::READY => self.ready(p)?,
            phase::NEGOTIATE => self.negotiate(p.header.tick, p.items)?,
            phase::MOVE => self.step(p.header.tick, p.items)?,
            phase::FINISH => {
                info!(agent = %self.me, refused = self.refused, "mission finished");
                self.leave_timings();
                return Ok(Some(Exit::Finished));
            }
            phase::ABORT => {
                info!(agent = %self.me, "the world ended the mission: leaving");
                self.leave_timings();
                return Ok(Some(Exit::Aborted));
            }
            other => {
                warn!(phase = other, "unknown phase");
                self.refused += 1;
            }
        }
        Ok(None)
    }

    /// Quiet for a while: is the world still there? (A few microseconds, only when idle; a
    /// dead world is seen within about WORLD_CHECK.)
    fn check_world(&mut self) -> Result<(), IpcError> {
        if self.last_heard.elapsed() > WORLD_CHECK && self.last_world_check.elapsed() > WORLD_CHECK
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
        Ok(())
    }
}
