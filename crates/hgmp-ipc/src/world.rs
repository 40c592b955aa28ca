//! The world-server process: creates the mission's services, waits for its agents to join, and
//! runs the engine's tick loop over [`IpcWorld`], the iceoryx2 `Transport`. Each phase ends at a
//! barrier: the world waits for every live agent's message of that phase, up to the phase
//! deadline; an agent that misses it is named in the log and the report, and the mission goes
//! on without its message.

use crate::env::{MissionEnv, MissionFile};
use crate::error::IpcError;
use crate::liveness::ProcId;
use crate::services::{self, Pub, S, Services, Sizes, Sub};
use crate::slots;
use crate::supervise::{self, Supervisor, WorldLine};
use hgmp_engine::transport::{Announced, Transport, TransportError};
use hgmp_model::messages::{
    AgentId, Announcement, MapShare, NegotiationReport, Observation, Role, Step,
};
use hgmp_model::metrics::Report;
use hgmp_model::world::World;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::convert::{self, Expect};
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, Phase, phase};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

/// How often a waiting world asks iceoryx2 for dead nodes.
const DEAD_CHECK: Duration = Duration::from_millis(20);

/// Most samples the barrier takes from `up` before it looks at the clock again.
const DRAIN_BUDGET: u32 = 256;

/// Deadlines missed in a row after which the world stops waiting for an agent.
pub const LOST_AFTER: u32 = 3;

/// An agent the world gave up on, when and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loss {
    pub agent: AgentId,
    pub tick: u32,
    pub why: &'static str,
    /// `supervise::DEAD_NODE`, `supervise::EXITED` or `supervise::DEADLINE`.
    pub how: &'static str,
}

/// A phase an agent did not finish in time.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Miss {
    pub agent: AgentId,
    pub tick: u32,
    pub phase: &'static str,
}

/// The world's side of the iceoryx2 transport.
pub struct IpcWorld {
    mission: u64,
    agents: Vec<AgentId>,
    deadline: Duration,
    /// Busy-poll this long for replies before blocking (keeps a core awake: see BENCHMARKS.md).
    spin: Duration,
    /// `runtime.fuse_phases`: phase 2's results come with the reply to phase 1, and the steps
    /// with the reply to phase 3; phases 4 and 5 are only signalled if someone is ready.
    fuse: bool,
    /// Fused replies waiting for the phase they belong to.
    pending_announce: Vec<Option<ToWorld>>,
    pending_steps: Vec<Option<ToWorld>>,
    readiness_sent: bool,
    phase_pub: Pub<Phase>,
    obs_pub: Pub<[ObservationWire]>,
    board_pub: Pub<[BoardItem]>,
    up_sub: Sub<ToWorld>,
    listener: Listener<S>,
    notifiers: Vec<Notifier<S>>,
    /// The node id each slot joined from: later messages must come from it.
    joined: Vec<Option<iceoryx2::identifiers::UniqueNodeId>>,
    pids: Vec<u32>,
    /// The process each slot joined from, where it runs on this host (checked for death).
    procs: Vec<Option<ProcId>>,
    /// Agents that missed a phase deadline, in order.
    pub misses: Vec<Miss>,
    /// Deadlines missed in a row, by slot.
    missed_in_a_row: Vec<u32>,
    /// Slots given up on: no longer waited for (until they join again).
    lost: Vec<bool>,
    /// Every loss, in order.
    pub losses: Vec<Loss>,
    /// The tick of the phase being waited for (for the record of losses).
    tick: u32,
    /// Lost slots already handed to the world.
    reported_lost: Vec<bool>,
    /// JOIN messages that came while the world waited for something else: (slot, node, pid).
    pending_joins: Vec<(usize, iceoryx2::identifiers::UniqueNodeId, u32)>,
    /// Slots that rejoined at the start of this tick (their recovered tasks go out with it),
    /// and whether the launcher restarted them (else they came back by themselves).
    rejoined_now: Vec<(usize, bool)>,
    /// Every agent that came back, in order.
    pub recoveries: Vec<hgmp_model::metrics::Recovery>,
    /// How long the world waits for a restarted agent to join.
    join_timeout: Duration,
    /// Requests each agent said got no answer from a gatherer in time: (agent, count), in the
    /// order they were first reported; and what each slot's current process said last.
    pub unanswered: Vec<(AgentId, u32)>,
    unanswered_last: Vec<u32>,
    /// What each slot's current process said it refused so far (with its last step), and what
    /// earlier processes of the slot had refused.
    agent_refused: Vec<u32>,
    agent_refused_before: Vec<u32>,
    /// The launcher, when it started the world (`hgmp world --launched`).
    supervisor: Option<Supervisor>,
    /// Agents whose process the launcher saw exit before they joined (again).
    died_unjoined: Vec<AgentId>,
    /// Why the mission was ended from outside (a signal, the launcher), once it was.
    pub stopped: Option<String>,
    invalid: u32,
    // Declared last: dropped after the ports.
    _services: Services,
    node: Node<S>,
}

impl IpcWorld {
    /// Create the mission's services and the world's ports.
    pub fn create(
        env: &MissionEnv,
        world: &World,
        deadline: Duration,
        spin: Duration,
        fuse: bool,
    ) -> Result<Self, IpcError> {
        let agents: Vec<AgentId> = world.agents().collect();
        let p = world.params();
        let sizes = Sizes {
            agents: agents.len(),
            hunters: agents.iter().filter(|a| a.role == Role::Hunter).count(),
            gatherers: agents.iter().filter(|a| a.role == Role::Gatherer).count(),
        };
        let node = services::node(env, "world")?;
        let sv = services::create(&node, env, sizes)?;
        let port =
            |what: &str, e: &dyn std::fmt::Debug| IpcError::iox(format!("world port {what}"), e);
        let phase_pub = sv
            .phase
            .publisher_builder()
            .create()
            .map_err(|e| port("phase", &e))?;
        // One observation per agent, then the tasks handed back to rejoining gatherers.
        let obs_pub = sv
            .obs
            .publisher_builder()
            .initial_max_slice_len(
                agents.len().max(1) + sizes.gatherers * p.gatherer_queue as usize,
            )
            .create()
            .map_err(|e| port("obs", &e))?;
        let board_pub = sv
            .board
            .publisher_builder()
            .initial_max_slice_len(agents.len() + p.hunters as usize + 1)
            .create()
            .map_err(|e| port("board", &e))?;
        let up_sub = sv
            .up
            .subscriber_builder()
            .create()
            .map_err(|e| port("up", &e))?;
        let listener = sv
            .world_event
            .listener_builder()
            .create()
            .map_err(|e| port("ev/world", &e))?;
        let notifiers = sv
            .agent_events
            .iter()
            .map(|f| {
                f.notifier_builder()
                    .create()
                    .map_err(|e| port("ev/<slot>", &e))
            })
            .collect::<Result<_, _>>()?;
        let n_agents = agents.len();
        Ok(IpcWorld {
            mission: env.id,
            joined: vec![None; agents.len()],
            pids: vec![0; agents.len()],
            procs: vec![None; agents.len()],
            agents,
            deadline,
            spin,
            fuse,
            pending_announce: Vec::new(),
            pending_steps: Vec::new(),
            readiness_sent: true,
            phase_pub,
            obs_pub,
            board_pub,
            up_sub,
            listener,
            notifiers,
            misses: Vec::new(),
            missed_in_a_row: vec![0; n_agents],
            lost: vec![false; n_agents],
            reported_lost: vec![false; n_agents],
            pending_joins: Vec::new(),
            rejoined_now: Vec::new(),
            recoveries: Vec::new(),
            join_timeout: Duration::from_secs(20),
            unanswered: Vec::new(),
            unanswered_last: vec![0; n_agents],
            agent_refused: vec![0; n_agents],
            agent_refused_before: vec![0; n_agents],
            supervisor: None,
            died_unjoined: Vec::new(),
            stopped: None,
            losses: Vec::new(),
            tick: 0,
            invalid: 0,
            _services: sv,
            node,
        })
    }

    /// Slots whose process is dead, marked lost: iceoryx2 sees its node dead (its stale
    /// resources are removed), the launcher saw it exit, or the kernel has no such process any
    /// more (a process killed while its node was being made leaves no dead node).
    fn find_dead(&mut self) -> Vec<usize> {
        let mut dead: Vec<(usize, &'static str)> = Vec::new();
        for slot in self.dead_nodes() {
            dead.push((slot, supervise::DEAD_NODE));
        }
        for slot in self.exited() {
            dead.push((slot, supervise::EXITED));
        }
        self.mark_dead(dead)
    }

    /// As [`Self::find_dead`], from what the launcher said only (cheap: at every tick).
    fn launcher_dead(&mut self) -> Vec<usize> {
        let dead = self
            .launcher_deaths()
            .into_iter()
            .map(|slot| (slot, supervise::EXITED))
            .collect();
        self.mark_dead(dead)
    }

    fn mark_dead(&mut self, dead: Vec<(usize, &'static str)>) -> Vec<usize> {
        let mut out = Vec::new();
        for (slot, how) in dead {
            if self.lost[slot] || out.contains(&slot) {
                continue;
            }
            let agent = self.agents[slot];
            let why = if how == supervise::DEAD_NODE {
                "its process died (iceoryx2 dead-node detection)"
            } else {
                "its process exited"
            };
            warn!(%agent, "{why}: the mission goes on without it");
            self.lost[slot] = true;
            self.losses.push(Loss {
                agent,
                tick: self.tick,
                why,
                how,
            });
            out.push(slot);
        }
        out
    }

    /// Joined slots whose iceoryx2 node is dead (their stale resources removed).
    fn dead_nodes(&self) -> Vec<usize> {
        let mut dead = Vec::new();
        let joined = &self.joined;
        let _ = Node::<S>::list(self.node.config(), |state| {
            if let iceoryx2::node::NodeState::Dead(v) = &state {
                let id = *iceoryx2::node::NodeView::id(v);
                if let Some(slot) = joined.iter().position(|j| *j == Some(id)) {
                    dead.push(slot);
                }
                let _ = v.clone().try_remove_stale_resources();
            }
            CallbackProgression::Continue
        });
        dead
    }

    /// Joined slots whose process exited: the launcher said so (for the process the slot
    /// joined with), or the kernel has it no more. Deaths of processes that had not joined
    /// are kept in `died_unjoined`.
    fn exited(&mut self) -> Vec<usize> {
        let mut out = self.launcher_deaths();
        for (slot, p) in self.procs.iter().enumerate() {
            if p.is_some_and(|p| !p.alive()) && self.joined[slot].is_some() {
                out.push(slot);
            }
        }
        out
    }

    /// Joined slots whose process the launcher saw exit.
    fn launcher_deaths(&mut self) -> Vec<usize> {
        let mut out = Vec::new();
        let died = match &mut self.supervisor {
            Some(s) => s.take_died(),
            None => Vec::new(),
        };
        for (agent, pid) in died {
            match self.agents.binary_search(&agent) {
                Ok(slot) if self.joined[slot].is_some() && self.pids[slot] == pid => out.push(slot),
                Ok(_) => self.died_unjoined.push(agent),
                Err(_) => {}
            }
        }
        out
    }

    /// Why the mission must end now: a signal, or the launcher (it said stop, or is gone).
    fn must_stop(&mut self) -> Option<String> {
        if self.stopped.is_none() {
            if services::termination_requested(&self.node) {
                self.stopped = Some("interrupted by a signal".into());
            } else if let Some(why) = self.supervisor.as_mut().and_then(|s| s.ended()) {
                self.stopped = Some(why);
            }
        }
        self.stopped.clone()
    }

    fn check_stop(&mut self) -> Result<(), TransportError> {
        match self.must_stop() {
            Some(why) => Err(TransportError::Other(why)),
            None => Ok(()),
        }
    }

    /// Whether the launcher that started this world is gone (its input closed).
    pub fn launcher_gone(&self) -> bool {
        self.stopped
            .as_deref()
            .is_some_and(|s| s.starts_with("the launcher is gone"))
    }

    /// Wait (at most `timeout`) until no agent's node of the mission is alive (observers and
    /// the world's own nodes do not count).
    pub fn wait_for_agents_to_leave(&self, timeout: Duration) {
        let end = Instant::now() + timeout;
        let names: Vec<String> = self
            .agents
            .iter()
            .map(|a| format!("{}-{}", a.role.name(), a.index))
            .collect();
        loop {
            let mut others = 0;
            let _ = Node::<S>::list(self.node.config(), |state| {
                if let iceoryx2::node::NodeState::Alive(v) = &state
                    && iceoryx2::node::NodeView::details(v)
                        .as_ref()
                        .is_some_and(|d| names.iter().any(|n| n == d.name().as_str()))
                {
                    others += 1;
                }
                CallbackProgression::Continue
            });
            if others == 0 || Instant::now() >= end {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// The agents the world stopped waiting for.
    pub fn lost(&self) -> Vec<AgentId> {
        self.agents
            .iter()
            .zip(&self.lost)
            .filter(|(_, l)| **l)
            .map(|(a, _)| *a)
            .collect()
    }

    /// The process ids the agents joined with, in slot order (0: not joined).
    pub fn pids(&self) -> &[u32] {
        &self.pids
    }

    /// The slot a JOIN message is for, if it is a well-formed join of an agent of the mission.
    fn join_slot(&self, m: &ToWorld) -> Option<usize> {
        let ok = convert::check(
            &m.header,
            Expect {
                mission: self.mission,
                kind: kind::JOIN,
                tick: None,
            },
        )
        .is_ok();
        let slot = m.header.sender as usize;
        let fits = ok
            && slot < self.agents.len()
            && convert::role_from_wire(m.role).ok() == Some(self.agents[slot].role)
            && m.index == self.agents[slot].index;
        fits.then_some(slot)
    }

    /// Set the supervisor (the launcher) and how long to wait for restarted agents.
    pub fn supervise(&mut self, supervisor: Supervisor, join_timeout: Duration) {
        self.supervisor = Some(supervisor);
        self.join_timeout = join_timeout;
    }

    /// Forget the process a slot joined from (it died before the mission started): the slot
    /// waits for a new process to join.
    fn unbind(&mut self, slot: usize, why: &str) {
        if self.joined[slot].is_some() {
            info!(agent = %self.agents[slot], "{why}: waiting for it to join again");
        }
        self.joined[slot] = None;
        self.pids[slot] = 0;
        self.procs[slot] = None;
    }

    /// Bind `slot` to the process that sent its JOIN; false if that process is gone already.
    fn bind(&mut self, slot: usize, node: iceoryx2::identifiers::UniqueNodeId, pid: u32) -> bool {
        let proc = ProcId::of(pid);
        if pid != 0 && proc.is_none() {
            return false;
        }
        self.joined[slot] = Some(node);
        self.pids[slot] = pid;
        self.procs[slot] = proc;
        true
    }

    /// Whether the process bound to `slot` is known to be dead.
    fn bound_dead(&self, slot: usize) -> bool {
        self.procs[slot].is_some_and(|p| !p.alive())
    }

    /// Wait until every agent has joined, or name the missing ones when `timeout` passed with
    /// no new join (a large team on few cores takes longer to start than `timeout`, but it
    /// keeps joining). A process
    /// that dies after its JOIN (the launcher says so, or the kernel has it no more) frees its
    /// slot for the next process of that agent (the launcher's restart, or one started by hand).
    pub fn wait_for_joins(&mut self, timeout: Duration) -> Result<(), IpcError> {
        let mut end = Instant::now() + timeout;
        loop {
            if let Some(why) = self.must_stop() {
                return Err(IpcError::Stopped(why));
            }
            for slot in self.exited() {
                self.unbind(
                    slot,
                    &format!("{} died before the mission started", self.agents[slot]),
                );
            }
            self.died_unjoined.clear();
            for slot in self.dead_nodes() {
                self.unbind(
                    slot,
                    &format!("{} died before the mission started", self.agents[slot]),
                );
            }
            while let Some(s) = self
                .up_sub
                .receive()
                .map_err(|e| IpcError::iox("receiving on up", e))?
            {
                let m = *s.payload();
                let node = s.header().node_id();
                // First join wins: a JOIN for a slot that joined from another node is forged,
                // unless the process that joined first is dead.
                let Some(slot) = self.join_slot(&m).filter(|&slot| {
                    self.joined[slot].is_none_or(|j| j == node) || self.bound_dead(slot)
                }) else {
                    self.invalid += 1;
                    debug!(sender = m.header.sender, "refused a join message");
                    continue;
                };
                let first = self.joined[slot] != Some(node);
                if !self.bind(slot, node, m.pid_or_phase) {
                    debug!(agent = %self.agents[slot], "a join from a process that is gone");
                    continue;
                }
                if first {
                    info!(agent = %self.agents[slot], pid = m.pid_or_phase, "joined");
                    end = Instant::now() + timeout;
                }
            }
            if self.joined.iter().all(|j| j.is_some()) {
                // A last look before the start: a process that died right after its JOIN
                // frees its slot now, not as a loss in the first tick.
                let dead: Vec<usize> = self.exited().into_iter().chain(self.dead_nodes()).collect();
                self.died_unjoined.clear();
                if dead.is_empty() {
                    return Ok(());
                }
                for slot in dead {
                    let why = format!("{} died before the mission started", self.agents[slot]);
                    self.unbind(slot, &why);
                }
                continue;
            }
            if Instant::now() >= end {
                let missing: Vec<String> = self
                    .agents
                    .iter()
                    .zip(&self.joined)
                    .filter(|(_, j)| j.is_none())
                    .map(|(a, _)| a.to_string())
                    .collect();
                return Err(IpcError::JoinTimeout {
                    timeout_ms: timeout.as_millis() as u64,
                    missing: missing.join(", "),
                });
            }
            services::block(&self.listener, Duration::from_millis(50))?;
        }
    }

    /// Keep a JOIN that came during a phase for the start of the next tick (a lost agent
    /// coming back); any other join is refused.
    fn stash_join(&mut self, m: &ToWorld, node: iceoryx2::identifiers::UniqueNodeId) {
        let slot = self.join_slot(m);
        if let Some(slot) = slot {
            self.died_unjoined.retain(|a| *a != self.agents[slot]);
        }
        match slot {
            Some(slot) if self.lost[slot] && self.reported_lost[slot] => {
                self.pending_joins.push((slot, node, m.pid_or_phase))
            }
            _ => {
                // Counted, not logged at warn: a flood of forged joins must not fill a log
                // pipe and block the world.
                self.invalid += 1;
                debug!(sender = m.header.sender, "refused a join message");
            }
        }
    }

    /// Take the stashed joins of lost slots in: those slots take part again from this tick.
    fn admit(&mut self, out: &mut Vec<AgentId>) {
        for (slot, node, pid) in std::mem::take(&mut self.pending_joins) {
            if !self.lost[slot] {
                continue;
            }
            let agent = self.agents[slot];
            if !self.bind(slot, node, pid) {
                debug!(%agent, "a join from a process that is gone");
                continue;
            }
            info!(%agent, pid, tick = self.tick, "rejoined");
            self.lost[slot] = false;
            self.reported_lost[slot] = false;
            self.missed_in_a_row[slot] = 0;
            self.agent_refused_before[slot] += std::mem::take(&mut self.agent_refused[slot]);
            self.unanswered_last[slot] = 0;
            self.rejoined_now.push((slot, false));
            out.push(agent);
        }
    }

    fn header(&self, tick: u32, kind: u16) -> Header {
        Header::new(self.mission, tick, WORLD, kind)
    }

    /// Publish the start of a phase and wake every agent.
    fn signal(&mut self, tick: u32, p: u32, items: u32) -> Result<(), TransportError> {
        let msg = Phase {
            header: self.header(tick, world_to_agent::kind::PHASE),
            phase: p,
            items,
        };
        self.phase_pub
            .send_copy(msg)
            .map_err(|e| other("publishing the phase", e))?;
        for n in &self.notifiers {
            // A dead agent's listener is gone; the deadline tells who is missing.
            let _ = n.notify();
        }
        Ok(())
    }

    /// Publish the start of the mission (every agent joined).
    pub fn start(&mut self) -> Result<(), IpcError> {
        self.signal(0, phase::START, 0)
            .map_err(|e| IpcError::Other(e.to_string()))
    }

    /// Collect one message of `kinds` from every slot that `expected` selects, for this tick,
    /// until the phase deadline. Returns the messages by slot.
    fn barrier(
        &mut self,
        tick: u32,
        p: u32,
        kinds: &[u16],
        expected: impl Fn(AgentId) -> bool,
    ) -> Result<Vec<Option<ToWorld>>, TransportError> {
        let n = self.agents.len();
        let mut got: Vec<Option<ToWorld>> = vec![None; n];
        let mut want: Vec<bool> = self
            .agents
            .iter()
            .zip(&self.lost)
            .map(|(&a, &lost)| expected(a) && !lost)
            .collect();
        let mut missing = want.iter().filter(|&&w| w).count();
        let start = Instant::now();
        let end = start + self.deadline;
        let mut next_dead_check = start + DEAD_CHECK;
        self.tick = tick;
        while missing > 0 {
            // A flood on `up` must not keep the world from its deadline: look at the clock
            // after at most this many samples.
            let mut budget = DRAIN_BUDGET;
            while budget > 0
                && let Some(s) = self
                    .up_sub
                    .receive()
                    .map_err(|e| other("receiving on up", e))?
            {
                budget -= 1;
                let m = *s.payload();
                if m.header.kind == kind::JOIN {
                    self.stash_join(&m, s.header().node_id());
                    continue;
                }
                let slot = m.header.sender as usize;
                let from_joined = slot < n && self.joined[slot] == Some(s.header().node_id());
                let header_ok = kinds.iter().any(|&k| {
                    convert::check(
                        &m.header,
                        Expect {
                            mission: self.mission,
                            kind: k,
                            tick: Some(tick),
                        },
                    )
                    .is_ok()
                });
                let phase_ok = m.header.kind != kind::DONE || m.pid_or_phase == p;
                if !(from_joined && header_ok && phase_ok && want[slot]) || got[slot].is_some() {
                    self.invalid += 1;
                    continue;
                }
                got[slot] = Some(m);
                self.missed_in_a_row[slot] = 0;
                missing -= 1;
                if missing == 0 {
                    break;
                }
            }
            if missing == 0 {
                break;
            }
            let now = Instant::now();
            if now - start < self.spin {
                std::hint::spin_loop();
                continue;
            }
            if now >= next_dead_check {
                // A process that died is seen at once (iceoryx2's dead-node detection, the
                // launcher, the kernel): stop waiting for it rather than for the deadline.
                next_dead_check = now + DEAD_CHECK;
                self.check_stop()?;
                for slot in self.find_dead() {
                    if want[slot] && got[slot].is_none() {
                        want[slot] = false;
                        missing -= 1;
                    }
                }
                if missing == 0 {
                    break;
                }
            }
            if now >= end {
                for (slot, g) in got.iter().enumerate() {
                    if want[slot] && g.is_none() {
                        let agent = self.agents[slot];
                        warn!(%agent, tick, phase = phase::name(p), "missed the phase deadline");
                        self.misses.push(Miss {
                            agent,
                            tick,
                            phase: phase::name(p),
                        });
                        self.missed_in_a_row[slot] += 1;
                        if self.missed_in_a_row[slot] >= LOST_AFTER {
                            warn!(%agent, tick, "no reply in {LOST_AFTER} phases in a row: the mission goes on without it");
                            self.lost[slot] = true;
                            self.losses.push(Loss {
                                agent,
                                tick,
                                why: "no reply in 3 phases in a row",
                                how: supervise::DEADLINE,
                            });
                        }
                    }
                }
                break;
            }
            if budget == 0 {
                // More may be waiting (a flood): read on rather than wait for a notification.
                continue;
            }
            services::block(&self.listener, (end - now).min(DEAD_CHECK))
                .map_err(|e| TransportError::Other(e.to_string()))?;
            self.check_stop()?;
        }
        Ok(got)
    }
}

fn other(what: &str, e: impl std::fmt::Debug) -> TransportError {
    TransportError::Other(format!("{what}: {e:?}"))
}

impl Transport for IpcWorld {
    fn begin_tick(&mut self, tick: u32) -> Result<Vec<AgentId>, TransportError> {
        self.tick = tick;
        // Every tick, not only when the world waits: with quick agents it may never block.
        self.check_stop()?;
        let expected = match &mut self.supervisor {
            Some(s) if s.per_tick() => {
                let node = &self.node;
                let begun = s.begin(tick, || services::termination_requested(node));
                begun.map_err(|why| {
                    self.stopped = Some(why.clone());
                    TransportError::Other(why)
                })?
            }
            _ => Vec::new(),
        };
        // The launcher's word on processes that exited comes before its `go`: a fault it
        // played for this tick is seen in this tick.
        self.launcher_dead();
        let mut back = Vec::new();
        let end = Instant::now() + self.join_timeout;
        let mut all_lost_since: Option<Instant> = None;
        loop {
            while let Some(s) = self
                .up_sub
                .receive()
                .map_err(|e| other("receiving on up", e))?
            {
                let m = *s.payload();
                if m.header.kind == kind::JOIN {
                    self.stash_join(&m, s.header().node_id());
                } else {
                    // A late reply to the last tick, or noise.
                    self.invalid += 1;
                }
            }
            self.admit(&mut back);
            self.launcher_dead();
            let died = &self.died_unjoined;
            let waiting: Vec<&AgentId> = expected
                .iter()
                .filter(|a| !back.contains(a) && !died.contains(a))
                .collect();
            for a in expected.iter().filter(|a| died.contains(a)) {
                warn!(agent = %a, tick, "a restarted agent died before it joined");
            }
            self.died_unjoined.retain(|a| !expected.contains(a));
            let all_lost = self.lost.iter().all(|&l| l) && self.pending_joins.is_empty();
            if waiting.is_empty() && !all_lost {
                break;
            }
            if all_lost && waiting.is_empty() {
                // Nobody is left to run the mission. A launcher that restarts agents says
                // `stop` when none will come back; otherwise wait for one to join again.
                let per_tick = self.supervisor.as_ref().is_some_and(|s| s.per_tick());
                let since = *all_lost_since.get_or_insert_with(Instant::now);
                let last = self
                    .losses
                    .last()
                    .map(|l| format!(" (the last, {}, in tick {})", l.agent, l.tick));
                if per_tick {
                    break;
                }
                if self.supervisor.is_some() || since.elapsed() >= self.join_timeout {
                    let why = format!(
                        "every agent was lost{} and none joined again",
                        last.unwrap_or_default()
                    );
                    self.stopped = Some(why.clone());
                    return Err(TransportError::Other(why));
                }
            }
            if Instant::now() >= end && !waiting.is_empty() {
                for a in waiting {
                    warn!(agent = %a, tick, "a restarted agent did not join in time");
                }
                break;
            }
            services::block(&self.listener, Duration::from_millis(50))
                .map_err(|e| TransportError::Other(e.to_string()))?;
            self.check_stop()?;
        }
        for (slot, restarted) in &mut self.rejoined_now {
            *restarted = expected.contains(&self.agents[*slot]);
        }
        back.sort();
        Ok(back)
    }

    fn observe(
        &mut self,
        tick: u32,
        observations: Vec<(AgentId, Observation)>,
    ) -> Result<(), TransportError> {
        let h = self.header(tick, world_to_agent::kind::OBSERVATION);
        let mut wires: Vec<ObservationWire> = observations
            .iter()
            .enumerate()
            .map(|(slot, (_, o))| {
                let mut w = convert::observation_to_wire(h, slot as u32, o);
                if self.lost[slot] {
                    w.status = world_to_agent::status::LOST;
                }
                // Who may speak for each slot: agents check readiness and requests against it.
                let node = self.joined.get(slot).copied().flatten();
                w.node = convert::node_to_wire(node.map_or(0, |n| n.value()));
                w
            })
            .collect();
        for (slot, restarted) in std::mem::take(&mut self.rejoined_now) {
            let recovered = &observations[slot].1.recovered;
            wires.extend(
                recovered
                    .iter()
                    .map(|r| convert::recovered_to_wire(h, slot as u32, r)),
            );
            let agent = self.agents[slot];
            let line = WorldLine::Rejoined {
                agent,
                tick,
                recovered: recovered.len() as u32,
            };
            if let Some(s) = &self.supervisor {
                s.say(&line);
            }
            self.recoveries.push(hgmp_model::metrics::Recovery {
                agent: agent.to_string(),
                tick,
                how: if restarted { "restart" } else { "rejoin" }.into(),
                tasks_recovered: recovered.len() as u32,
            });
        }
        let sample = self
            .obs_pub
            .loan_slice_uninit(wires.len())
            .map_err(|e| other("loaning obs", e))?;
        sample
            .write_from_fn(|i| wires[i])
            .send()
            .map_err(|e| other("sending obs", e))?;
        self.signal(tick, phase::OBSERVE, wires.len() as u32)?;
        if self.fuse {
            self.pending_announce =
                self.barrier(tick, phase::OBSERVE, &[kind::ANNOUNCE], |_| true)?;
        } else {
            self.barrier(tick, phase::OBSERVE, &[kind::DONE], |_| true)?;
        }
        Ok(())
    }

    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError> {
        let got = if self.fuse {
            std::mem::take(&mut self.pending_announce)
        } else {
            self.signal(tick, phase::ANNOUNCE, 0)?;
            self.barrier(tick, phase::ANNOUNCE, &[kind::ANNOUNCE], |_| true)?
        };
        let mut out = Announced::default();
        for (slot, m) in got.iter().enumerate() {
            let Some(m) = m else { continue };
            match convert::announce_from_wire(m, self.agents[slot]) {
                Ok((share, a, d)) => {
                    out.shares.push(share);
                    out.announcements.extend(a);
                    out.drops.extend(d);
                }
                Err(e) => {
                    warn!(agent = %self.agents[slot], "refused an announcement: {e}");
                    self.invalid += 1;
                }
            }
        }
        Ok(out)
    }

    fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Result<(), TransportError> {
        let h = self.header(tick, world_to_agent::kind::BOARD);
        // Slots are in sender order, which is `AgentId`'s order: a binary search finds one.
        let slot_of = |id: AgentId| {
            self.agents
                .binary_search(&id)
                .map_or(u32::MAX, |i| i as u32)
        };
        let items: Vec<BoardItem> = board
            .iter()
            .map(|a| convert::announcement_to_item(h, a))
            .chain(
                shares
                    .iter()
                    .map(|s| convert::share_to_item(h, slot_of(s.from), s)),
            )
            .collect();
        let sample = self
            .board_pub
            .loan_slice_uninit(items.len())
            .map_err(|e| other("loaning board", e))?;
        sample
            .write_from_fn(|i| items[i])
            .send()
            .map_err(|e| other("sending board", e))?;
        self.signal(tick, phase::READY, items.len() as u32)?;
        if self.fuse {
            self.pending_steps = self.barrier(tick, phase::READY, &[kind::STEP], |_| true)?;
            // An agent that missed the deadline may have sent readiness: play safe.
            self.readiness_sent = self
                .pending_steps
                .iter()
                .any(|m| m.is_none_or(|m| m.readiness_sent != 0));
        } else {
            self.barrier(tick, phase::READY, &[kind::DONE], |_| true)?;
        }
        Ok(())
    }

    fn negotiate(&mut self, tick: u32) -> Result<Vec<NegotiationReport>, TransportError> {
        if self.fuse && !self.readiness_sent {
            // Nobody is ready: nobody negotiates, and the steps sent with phase 3 stand.
            return Ok(Vec::new());
        }
        self.signal(tick, phase::NEGOTIATE, 0)?;
        let got = self.barrier(tick, phase::NEGOTIATE, &[kind::DONE, kind::REPORT], |a| {
            a.role == Role::Hunter
        })?;
        let mut reports = Vec::new();
        for (slot, m) in got.iter().enumerate() {
            let Some(m) = m.filter(|m| m.header.kind == kind::REPORT) else {
                continue;
            };
            match convert::report_from_wire(&m, self.agents[slot].index) {
                Ok(r) => reports.push(r),
                Err(e) => {
                    warn!(agent = %self.agents[slot], "refused a report: {e}");
                    self.invalid += 1;
                }
            }
        }
        Ok(reports)
    }

    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError> {
        let got = if self.fuse && !self.readiness_sent {
            std::mem::take(&mut self.pending_steps)
        } else {
            self.signal(tick, phase::MOVE, 0)?;
            self.barrier(tick, phase::MOVE, &[kind::STEP], |_| true)?
        };
        let mut steps = Vec::new();
        for (slot, m) in got.iter().enumerate() {
            let Some(m) = m else { continue };
            self.agent_refused[slot] = self.agent_refused[slot].max(m.refused);
            let more = m.unanswered.saturating_sub(self.unanswered_last[slot]);
            if more > 0 {
                self.unanswered_last[slot] = m.unanswered;
                let agent = self.agents[slot];
                match self.unanswered.iter_mut().find(|(a, _)| *a == agent) {
                    Some((_, n)) => *n += more,
                    None => self.unanswered.push((agent, more)),
                }
            }
            match convert::step_from_wire(m) {
                Ok(s) => steps.push((self.agents[slot], s)),
                Err(e) => {
                    warn!(agent = %self.agents[slot], "refused a step: {e}");
                    self.invalid += 1;
                }
            }
        }
        Ok(steps)
    }

    fn finish(&mut self, report: &Report) -> Result<(), TransportError> {
        self.signal(report.mission.ticks, phase::FINISH, 0)
    }

    fn take_lost(&mut self) -> Vec<AgentId> {
        let mut out = Vec::new();
        for (slot, lost) in self.lost.iter().enumerate() {
            if *lost && !self.reported_lost[slot] {
                self.reported_lost[slot] = true;
                out.push(self.agents[slot]);
            }
        }
        if let Some(s) = &self.supervisor {
            for agent in &out {
                if let Some(l) = self.losses.iter().rev().find(|l| l.agent == *agent) {
                    s.say(&WorldLine::Lost {
                        agent: *agent,
                        tick: l.tick,
                        how: l.how.to_owned(),
                    });
                }
            }
        }
        out
    }

    /// What the world refused, and what the agents said they refused.
    fn refused_messages(&self) -> u32 {
        let agents = self.agent_refused.iter().chain(&self.agent_refused_before);
        agents.fold(self.invalid, |sum, &n| sum.saturating_add(n))
    }
}

/// What `hgmp world` needs.
#[derive(Clone, Debug)]
pub struct WorldArgs {
    pub mission: String,
    pub config: Option<std::path::PathBuf>,
    pub overrides: Vec<String>,
    /// Started by a launcher (`supervise`): read its lines on standard input (an agent's
    /// process exited, stop; its input closing means it is gone), print ready, started, losses
    /// and rejoins on standard output.
    pub launched: bool,
    /// Also wait for the launcher's `go` before every tick (it plays faults and restarts).
    pub supervised: bool,
}

/// What a world process produced.
pub struct WorldOutcome {
    /// Why the mission stopped before its end (the report is then marked incomplete).
    pub failure: Option<IpcError>,
    /// The launcher that started the world is gone (its input closed).
    pub launcher_gone: bool,
    pub losses: Vec<Loss>,
    pub params: hgmp_model::params::Params,
    pub report: Report,
    pub digests: String,
    pub misses: Vec<Miss>,
}

/// Run a whole mission as the world server: take the mission's name, write the mission file,
/// create the services, wait for the agents, tick to the end, tell the agents to stop.
/// `on_tick` sees every tick (progress).
pub fn serve(args: &WorldArgs, mut on_tick: impl FnMut(&World)) -> Result<WorldOutcome, IpcError> {
    let env = MissionEnv::new(&args.mission)?;
    let config_text = match &args.config {
        Some(p) => hgmp_config::files::read_text(p, hgmp_config::files::CONFIG)
            .map_err(|e| IpcError::io(format!("reading {}", p.display()), e))?,
        None => String::new(),
    };
    let base_dir = crate::env::base_dir_of(args.config.as_deref());
    let me = crate::liveness::ProcId::me();
    let file = MissionFile {
        name: args.mission.clone(),
        config_text,
        base_dir,
        overrides: args.overrides.clone(),
        world_pid: me.pid,
        world_start: me.start,
    };
    let mission = file.mission()?;
    let mut world = World::new(&mission.params).map_err(|e| IpcError::Other(e.to_string()))?;
    world.check_every_tick(true);
    debug_assert_eq!(
        world.agents().collect::<Vec<_>>(),
        slots::agents(&mission.params)
    );
    // The name is this world's before anything of the mission is touched: a second world of
    // a running mission's name is refused here and harms nothing.
    let _lock = crate::lock::MissionLock::acquire(&crate::env::runtime_root(), &args.mission)?;
    // A crashed earlier run of the same name may have left files behind.
    env.cleanup();
    std::fs::create_dir_all(&env.dir)
        .map_err(|e| IpcError::io(format!("creating {}", env.dir.display()), e))?;
    let rt = mission.runtime;
    let mut transport = IpcWorld::create(
        &env,
        &world,
        Duration::from_millis(rt.phase_deadline_ms),
        Duration::from_micros(rt.spin_us),
        rt.fuse_phases,
    )?;
    transport.join_timeout = Duration::from_millis(rt.join_timeout_ms);
    if args.launched || args.supervised {
        transport.supervise(
            Supervisor::stdio(args.supervised),
            Duration::from_millis(rt.join_timeout_ms),
        );
    }
    env.write_mission(&file)?;
    if args.launched {
        supervise::say(&WorldLine::Ready, None);
    }
    info!(mission = %args.mission, agents = world.agents().count(), "waiting for agents");
    let mut digests = String::new();
    let ran = (|| {
        transport.wait_for_joins(Duration::from_millis(rt.join_timeout_ms))?;
        if args.launched {
            supervise::say(&WorldLine::Started, None);
        }
        transport.start()?;
        hgmp_engine::run(&mut world, &mut transport, |w| {
            digests.push_str(&hgmp_engine::digest_line(w));
            on_tick(w);
        })
        .map_err(|e| match transport.stopped.clone() {
            Some(why) => IpcError::Stopped(why),
            None => IpcError::Other(e.to_string()),
        })
    })();
    if ran.is_err() {
        // Tell the agents to leave rather than wait for a world that is gone.
        let _ = transport.signal(world.tick(), phase::ABORT, 0);
    }
    let misses = std::mem::take(&mut transport.misses);
    let losses = std::mem::take(&mut transport.losses);
    let recoveries = std::mem::take(&mut transport.recoveries);
    let unanswered = std::mem::take(&mut transport.unanswered);
    let launcher_gone = transport.launcher_gone();
    // Let the agents go before removing the mission's files.
    transport.wait_for_agents_to_leave(Duration::from_secs(2));
    drop(transport);
    env.cleanup();
    let (mut report, failure) = match ran {
        Ok(r) => (r, None),
        // Nothing ran: no report to keep.
        Err(e) if world.tick() == 0 => return Err(e),
        Err(e) => {
            // What was measured so far is still a report: marked incomplete.
            warn!(tick = world.tick(), "mission interrupted: {e}");
            let mut r = world.report();
            r.complete = false;
            (r, Some(e))
        }
    };
    report.faults.detections = losses
        .iter()
        .map(|l| hgmp_model::metrics::Detection {
            agent: l.agent.to_string(),
            tick: l.tick,
            how: l.how.to_owned(),
            after_ticks: None,
            after_ms: None,
        })
        .collect();
    report.faults.detected = report.faults.detections.len() as u32;
    report.faults.recoveries = recoveries;
    report.degraded = crate::degraded::reasons(
        failure.as_ref().map(|e| (world.tick(), e.to_string())),
        &losses,
        &misses,
        &unanswered,
        &report.faults.recoveries,
    );
    info!(
        gathered = report.mission.gathered,
        ticks = report.mission.ticks,
        complete = report.complete,
        "mission ended"
    );
    Ok(WorldOutcome {
        failure,
        launcher_gone,
        params: mission.params,
        report,
        digests,
        misses,
        losses,
    })
}
