//! The world-server process: creates the mission's services, waits for its agents to join, and
//! runs the engine's tick loop over [`IpcWorld`], the iceoryx2 `Transport`. Each phase ends at a
//! barrier: the world waits for every live agent's message of that phase, up to the phase
//! deadline; an agent that misses it is named in the log and the report, and the mission goes
//! on without its message.
//!
//! - `roster.rs`: the slots' book (binding, deadlines, losses, rejoins, counts), sans-IO.
//! - this file: the world's ports and what it sees of dead processes and stop requests.
//! - `barrier.rs`: the waits (the joins before the start, a phase's barrier, the start of a
//!   tick) and the reading of `up`.
//! - `phases.rs`: the engine's `Transport`, one method a phase; `planned.rs`: the fault plan's
//!   changes at the start of a tick, planned kills within it, and the cut of an unplanned loss.
//! - `serve.rs`: `hgmp world`, a whole mission from the mission file to the report, a short
//!   loop around `life.rs`, the world process's stages as a sans-IO state machine.

mod barrier;
pub mod duties;
mod exits;
mod field;
mod life;
mod live;
mod phases;
mod planned;
mod refusals;
mod roster;
mod serve;

pub use refusals::{Refusals, Refused};
pub(crate) use roster::{LOST_AFTER, PLANNED};
pub use roster::{Loss, Miss, Roster};
pub use serve::{WorldArgs, WorldOutcome, serve};

use crate::error::{IpcError, Stop};
use crate::supervise::{self, Supervisor};
use crate::timings::Timings;
use hgmp_engine::transport::TransportError;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::world::World;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::convert;
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::world_to_agent::{self, BoardItem, ObservationWire, Phase, phase};
use hgmp_shm::{Away, Bell, Door, MissionEnv, ProcId, Pub, S, Services, Sizes, Waiter};
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use tracing::info;

/// How often a waiting world asks iceoryx2 for dead nodes.
const DEAD_CHECK: Duration = Duration::from_millis(20);

/// How often the world lists iceoryx2's nodes when nothing else saw a death: a listing reads
/// and parses every node's details file (about 50 us each, 25 ms with 500 agents), and the
/// launcher's, the kernel's and the pidfd watcher's looks see a local death first anyway.
const NODE_LIST: Duration = Duration::from_millis(500);

/// At most one part in this many of the world's time goes to periodic node listings: with 500
/// agents a listing (and the look at /proc that comes with it) takes ~40 ms, on the world's
/// critical path, so it is then taken every ~2 s instead of every `NODE_LIST`.
const NODE_LIST_SHARE: u32 = 50;

/// Most samples the barrier takes from `up` before it looks at the clock again.
const DRAIN_BUDGET: u32 = 256;

/// The world's side of the iceoryx2 transport.
pub struct IpcWorld {
    mission: u64,
    /// The slots, who joined from where, and what became of them.
    roster: Roster,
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
    /// This tick's agents that a negotiation involves, by slot (`phases::involved`), or none:
    /// everyone acts in phases 4 and 5.
    involved: Option<Vec<bool>>,
    /// A perfect network (`comms`): conversations end within the tick, so only the agents
    /// with readiness need phases 4 and 5.
    perfect_network: bool,
    phase_pub: Pub<Phase>,
    obs_pub: Pub<[ObservationWire]>,
    board_pub: Pub<[BoardItem]>,
    up_sub: hgmp_shm::UpSub,
    /// The world's door: agents ring it with their replies.
    waiter: Waiter,
    /// Every agent's bell, by slot.
    bells: Vec<Bell>,
    /// The tick of the phase being waited for (for the record of losses).
    tick: u32,
    /// This tick's planned losses during the tick: the slot, and the phase before which the
    /// world ends its process (`kill phase=...`).
    plan_cuts: Vec<(usize, hgmp_model::faults::Cut)>,
    /// By slot, the first phase of this tick whose message the world waited for in vain.
    missing_from: Vec<Option<u8>>,
    /// This tick's gatherers that fell silent to a hunter, as the hunters said in phase 4:
    /// (gatherer index, hunter index, requests of that hunter it answered before).
    silent_now: Vec<(u32, u32, u32)>,
    /// Replacements the plan had rejoin that did not join in time: (agent, tick).
    late: Vec<(AgentId, u32)>,
    /// How long the world waits for a restarted agent to join.
    join_timeout: Duration,
    /// The launcher, when it started the world (`hgmp world --launched`).
    supervisor: Option<Supervisor>,
    /// Why the mission was ended from outside (a signal, the launcher), once it was.
    stopped: Option<Stop>,
    /// What [`Transport::refused_messages`] last told the engine (the report's part of the
    /// refusals, counted at the mission's end; more may come while the agents are let go).
    refused_told: std::cell::Cell<u32>,
    /// Messages the world refused, by where they came from.
    refusals: refusals::Refusals,
    /// A pidfd per joined process: a barrier wakes when one exits (none: no pidfds here).
    exits: Option<exits::Exits>,
    /// When [`Self::dead_nodes`] is next due without a death seen otherwise (`NODE_LIST`).
    next_node_list: Instant,
    /// The team's frontier field, published every tick (`field.rs`), in missions that gain.
    team_field: Option<field::TeamField>,
    /// What the bridge to other hosts says (a process of its own, through the bells file):
    /// their agents gone, its refusals. For no slot without a bridge.
    away: Away,
    /// `--timings`: the world's book (off by default).
    timings: Timings,
    /// The gatherers' `peer` service (a gatherer-side allocator's messages; the world only
    /// holds it, so that it lives as long as the mission).
    _peers: Option<hgmp_shm::PeerFactory>,
    // Declared last: dropped after the ports.
    services: Services,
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
        let sizes = Sizes::of(&agents);
        let node = hgmp_shm::node(env, hgmp_shm::WORLD)?;
        // Before the services, which agents wait for: an agent that found them finds this too.
        let team_field = field::TeamField::create(env, world)?;
        let sv = hgmp_shm::create(&node, env, sizes)?;
        let peers = if p.route() == hgmp_model::params::TaskRoute::Claims {
            Some(hgmp_shm::create_peers(&node, env, sizes)?)
        } else {
            None
        };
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
            // Each claim or central assignment adds up to two entries (the world's word to
            // both parties, or the task handed to the gatherer).
            .initial_max_slice_len(
                agents.len().max(1) + sizes.gatherers * (p.gatherer_queue as usize + 2),
            )
            .create()
            .map_err(|e| port("obs", &e))?;
        let board_pub = sv
            .board
            .publisher_builder()
            .initial_max_slice_len(agents.len() + p.hunters as usize + 1)
            .create()
            .map_err(|e| port("board", &e))?;
        let up_sub = hgmp_shm::UpSub::create(&sv.up)?;
        let waiter = sv.bells.waiter(Door::World);
        // Their iceoryx2 notifiers are made when a door turns out evented (`signal_to`).
        let bells = (0..sizes.agents)
            .map(|slot| Bell::new(sv.bells.clone(), Door::Slot(slot as u32), None))
            .collect();
        Ok(IpcWorld {
            mission: env.id,
            roster: Roster::new(agents),
            deadline,
            spin,
            fuse,
            pending_announce: Vec::new(),
            pending_steps: Vec::new(),
            readiness_sent: true,
            involved: None,
            perfect_network: p.comms.is_perfect(),
            phase_pub,
            obs_pub,
            board_pub,
            up_sub,
            waiter,
            bells,
            tick: 0,
            plan_cuts: Vec::new(),
            missing_from: vec![None; sizes.agents],
            silent_now: Vec::new(),
            late: Vec::new(),
            join_timeout: Duration::from_secs(20),
            supervisor: None,
            stopped: None,
            refused_told: std::cell::Cell::new(0),
            refusals: refusals::Refusals::default(),
            exits: exits::Exits::start(env),
            next_node_list: Instant::now(),
            team_field,
            away: Away::new(&sv.bells, &[]),
            timings: Timings::default(),
            _peers: peers,
            services: sv,
            node,
        })
    }

    /// The agents of these slots join from other hosts: what the bridge says of them counts.
    pub(crate) fn bridged(&mut self, remote: &[usize]) {
        self.away = Away::new(&self.services.bells, remote);
    }

    /// The slots and the world's records of them (misses, losses, unanswered requests).
    pub fn roster(&self) -> &Roster {
        &self.roster
    }

    /// Why the mission was ended from outside, if it was.
    pub(crate) fn stopped(&self) -> Option<&Stop> {
        self.stopped.as_ref()
    }

    /// Set the supervisor (the launcher) and how long to wait for restarted agents.
    pub(crate) fn supervise(&mut self, supervisor: Supervisor, join_timeout: Duration) {
        self.supervisor = Some(supervisor);
        self.join_timeout = join_timeout;
    }

    /// Slots whose process is dead, marked lost: iceoryx2 sees its node dead (its stale
    /// resources are removed), the launcher saw it exit, or the kernel has no such process any
    /// more (a process killed while its node was being made leaves no dead node).
    fn find_dead(&mut self, exit_seen: bool) -> Vec<usize> {
        // The cheap looks first (the launcher's word, the kernel's), so that a death they see
        // counts before iceoryx2's node listing and its cleanup of the dead node's resources.
        // The kernel's look reads /proc for every slot (25,000 files a second with 500 agents
        // at every `DEAD_CHECK`): with the pidfd watcher it is taken when the watcher saw an
        // exit, and otherwise with the periodic node listing (`NODE_LIST`).
        let due = exit_seen || self.exits.is_none() || self.node_list_due();
        let listed = due.then(Instant::now);
        let exited = if due {
            self.exited()
        } else {
            self.launcher_deaths()
        };
        let exited = exited.into_iter().map(|s| (s, supervise::EXITED)).collect();
        let mut lost = self.mark_dead(exited);
        if lost.is_empty() && !due {
            return lost;
        }
        let dead = self.dead_nodes();
        if let Some(t) = listed {
            let next = Instant::now() + t.elapsed() * NODE_LIST_SHARE;
            self.next_node_list = self.next_node_list.max(next);
        }
        lost.extend(
            self.mark_dead(
                dead.into_iter()
                    .map(|s| (s, supervise::DEAD_NODE))
                    .collect(),
            ),
        );
        lost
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
        let tick = self.tick;
        let lost =
            |(slot, how): (usize, &'static str)| self.roster.lose(slot, tick, how).then_some(slot);
        dead.into_iter().filter_map(lost).collect()
    }

    /// Whether the periodic listing of iceoryx2's nodes is due (`NODE_LIST`); if so, the next
    /// is due a period later.
    fn node_list_due(&mut self) -> bool {
        let now = Instant::now();
        if now < self.next_node_list {
            return false;
        }
        self.next_node_list = now + NODE_LIST;
        true
    }

    /// Joined slots whose iceoryx2 node is dead (their stale resources removed).
    fn dead_nodes(&self) -> Vec<usize> {
        let mut dead = Vec::new();
        // A dead process may have left a file half made, on which iceoryx2 would wait forever.
        hgmp_shm::watch_stillborn(self.node.config(), || {
            let _ = Node::<S>::list(self.node.config(), |state| {
                if let iceoryx2::node::NodeState::Dead(v) = &state {
                    let id = iceoryx2::node::NodeView::id(v).value();
                    if let Some(slot) = self.roster.slot_of_node(id) {
                        dead.push(slot);
                    }
                    let _ = v.clone().try_remove_stale_resources();
                }
                CallbackProgression::Continue
            });
        });
        dead
    }

    /// Joined slots whose process exited: the launcher said so (for the process the slot
    /// joined with), or the kernel has it no more. Deaths of processes that had not joined
    /// are kept in the roster (`died_unjoined`).
    fn exited(&mut self) -> Vec<usize> {
        let mut out = self.launcher_deaths();
        out.extend(self.roster.exited(ProcId::alive));
        // Agents of other hosts whose liveliness token went (their bridge says so).
        let away = self.away.gone();
        out.extend(away.into_iter().filter(|&s| self.roster.node(s).is_some()));
        out
    }

    /// Joined slots whose process the launcher saw exit.
    fn launcher_deaths(&mut self) -> Vec<usize> {
        let died = match &mut self.supervisor {
            Some(s) => s.take_died(),
            None => Vec::new(),
        };
        let seen = |(agent, pid)| self.roster.launcher_saw_exit(agent, pid);
        died.into_iter().filter_map(seen).collect()
    }

    /// Why the mission must end now: a signal, or the launcher (it said stop, or is gone).
    fn must_stop(&mut self) -> Option<Stop> {
        if self.stopped.is_none() {
            if hgmp_shm::termination_requested(&self.node) {
                self.stopped = Some(Stop::Signal);
            } else if let Some(why) = self.supervisor.as_mut().and_then(|s| s.ended()) {
                self.stopped = Some(why);
            }
        }
        self.stopped.clone()
    }

    fn check_stop(&mut self) -> Result<(), TransportError> {
        match self.must_stop() {
            Some(why) => Err(TransportError::Other(why.to_string())),
            None => Ok(()),
        }
    }

    /// Stop the mission for `why` (an error for the engine).
    fn stop(&mut self, why: Stop) -> TransportError {
        let e = TransportError::Other(why.to_string());
        self.stopped = Some(why);
        e
    }

    /// Whether the launcher that started this world is gone (its input closed).
    pub(crate) fn launcher_gone(&self) -> bool {
        matches!(self.stopped, Some(Stop::LauncherGone(_)))
    }

    /// Wait (at most `timeout`) until no agent's node of the mission is alive (observers and
    /// the world's own nodes do not count).
    pub fn wait_for_agents_to_leave(&self, timeout: Duration) {
        let end = Instant::now() + timeout;
        while hgmp_shm::agents_alive(self.node.config(), self.roster.agents()) > 0
            && Instant::now() < end
        {
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// The slot a JOIN message is for, if it is a well-formed join of an agent of the mission.
    fn join_slot(&self, m: &ToWorld) -> Option<usize> {
        if !hgmp_shm::fits(&m.header, self.mission, kind::JOIN, None) {
            return None;
        }
        let role = convert::role_from_wire(m.role).ok();
        self.roster.join_slot(m.header.sender, role, m.index)
    }

    /// A message from `node` that names slot `sender` was refused (`join_pid`: the pid it
    /// said, if it was a JOIN): counted for the process a slot joined from, or for a stranger.
    /// A stranger's pid is asked of iceoryx2 when it is first seen, while its node surely
    /// lives (a JOIN may lie, and the node may be gone by the report).
    fn refused_from(&mut self, node: u128, sender: u32, join_pid: Option<u32>) {
        match self.roster.slot_of_node(node) {
            Some(slot) => self.refusals.joined(self.roster.agent(slot)),
            None => {
                let named = ((sender as usize) < self.roster.len())
                    .then(|| self.roster.agent(sender as usize));
                let pid = if self.refusals.knows(node) {
                    join_pid
                } else {
                    hgmp_shm::pid_of_node(self.node.config(), node).or(join_pid)
                };
                self.refusals.stranger(node, named, pid);
            }
        }
    }

    /// Forget the process a slot joined from (it died before the mission started): the slot
    /// waits for a new process to join.
    fn unbind(&mut self, slot: usize) {
        let agent = self.roster.agent(slot);
        if self.roster.unbind(slot) {
            info!(%agent, "{agent} died before the mission started: waiting for it to join again");
        }
    }

    fn header(&self, tick: u32, kind: u16) -> Header {
        Header::new(self.mission, tick, WORLD, kind).sent_at(self.timings.stamp())
    }

    /// Publish the start of a phase and wake every agent (phase 4: every hunter).
    fn signal(&mut self, tick: u32, p: u32, items: u32) -> Result<(), TransportError> {
        // Only hunters act on phase 4 (gatherers answer requests whenever they come and
        // generalists do not negotiate): waking the others costs a wake-up each and gives
        // nothing; they read the phase with the next one.
        let hunters_only = p == phase::NEGOTIATE;
        let roster = &self.roster;
        let wake: Vec<bool> = (0..self.bells.len())
            .map(|slot| !hunters_only || roster.agent(slot).role == Role::Hunter)
            .collect();
        self.signal_to(tick, p, items, &wake)
    }

    /// Publish the start of a phase and wake the agents `wake` selects (by slot).
    fn signal_to(
        &mut self,
        tick: u32,
        p: u32,
        items: u32,
        wake: &[bool],
    ) -> Result<(), TransportError> {
        let msg = Phase {
            header: self.header(tick, world_to_agent::kind::PHASE),
            phase: p,
            items,
        };
        self.phase_pub
            .send_copy(msg)
            .map_err(|e| other("publishing the phase", e))?;
        // Every agent: one ring at everyone's door, and each that waits on an iceoryx2 event
        // (a bridge's stand-in) on its own.
        let everyone = self.services.bells.broadcast() && wake.iter().all(|w| *w);
        if everyone {
            self.services.bells.ring(Door::Everyone);
        }
        for (slot, b) in self.bells.iter_mut().enumerate() {
            if !wake.get(slot).copied().unwrap_or(false) || (everyone && !b.evented()) {
                continue;
            }
            if !b.has_event() && b.evented() {
                // A bridge's stand-in for a remote agent waits on the iceoryx2 event.
                match self.services.agent_events[slot].notifier_builder().create() {
                    Ok(n) => b.set_event(n),
                    Err(e) => tracing::warn!(slot, "no notifier on ev/{slot}: {e:?}"),
                }
            }
            b.ring();
        }
        Ok(())
    }

    /// Publish the start of the mission (every agent joined).
    pub fn start(&mut self) -> Result<(), IpcError> {
        Ok(self.signal(0, phase::START, 0)?)
    }

    /// Tell the agents to leave rather than wait for a world that is gone.
    pub(crate) fn abort(&mut self, tick: u32) -> Result<(), IpcError> {
        Ok(self.signal(tick, phase::ABORT, 0)?)
    }
}

fn other(what: &str, e: impl std::fmt::Debug) -> TransportError {
    TransportError::Other(format!("{what}: {e:?}"))
}
