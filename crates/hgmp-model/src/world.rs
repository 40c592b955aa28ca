//! The world (SPEC section 2): the truth about tiles, tasks and positions; the exclusive sensor;
//! the books. It takes what agents report phase by phase, checks it against its own state, and
//! keeps the task-state invariant: every task is `hidden`, `held`, `assigned` or `gathered`,
//! never lost, never twice.
//!
//! Call order within a tick: `observe` (phase 1); `handle_share`, `handle_announcement`,
//! `handle_drop` (phase 2); `handle_report` (phase 4); `handle_step` for every agent, then
//! `end_tick` (phase 5). Each batch in sender order.

use crate::error::ProtocolError;
use crate::explore::Discs;
use crate::grid::{Grid, Tile};
use crate::known_map::KnownMap;
use crate::messages::{
    AgentId, Agreement, Announcement, AssignedTask, Drop, DropReason, NegotiationKind,
    NegotiationReport, Observation, Role, Sighting, Step, TaskId,
};
use crate::metrics::{AgentBook, AgentReport, MissionReport, Report, TaskTally, effectiveness};
use crate::params::{CostModel, Obstacles, Params, Scheme, StartPlacement};
use crate::reasoning::Reasoner;
use crate::rng::{self, Stream};
use crate::search;
use rand::RngExt;
use rand::rngs::ChaCha8Rng;
use serde::Serialize;
use std::collections::BTreeSet;
use std::sync::Arc;
use thiserror::Error;

const NO_TASK: u32 = u32::MAX;

/// How far from 1 the two shares of an agreement may sum (rounding in `1 - P`).
const SHARE_SUM_TOLERANCE: f64 = 1e-9;

/// A task's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskState {
    Hidden,
    Held {
        hunter: u32,
    },
    /// Assigned to a gatherer, or claimed by a generalist.
    Assigned {
        agent: AgentId,
    },
    Gathered,
}

/// Everything the world knows about one task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskRecord {
    pub id: TaskId,
    pub tile: Tile,
    pub state: TaskState,
    pub spawned_tick: u32,
    /// c^h of the hunter that holds or held it (booked at agreement).
    pub hunt_cost: f64,
    /// The gatherer's share P^g, once assigned.
    pub share_gatherer: f64,
    /// The assignee's odometer at assignment (for the cumulative cost model).
    pub assigned_odometer: f64,
}

/// Why a mission cannot be built.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum WorldError {
    #[error("the grid has {free} reachable free tiles, too few for {tasks} tasks")]
    TooFewTiles { free: usize, tasks: u32 },
    #[error("the map is {got_w}x{got_h}, but the parameters say {want_w}x{want_h}")]
    MapSize {
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
}

/// What happened in one tick, for recordings and observers (it changes nothing in the mission).
/// Cleared when the next tick begins (`observe`); complete after `end_tick`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TickLog {
    /// Agreements booked in phase 4, in hunter order.
    pub agreements: Vec<Agreement>,
    /// Tasks dropped by their hunters in phase 2.
    pub drops: Vec<Drop>,
    /// Tasks gathered in phase 5, by whom.
    pub gathered: Vec<(AgentId, TaskId)>,
    /// Tasks spawned at the end of the tick.
    pub spawned: Vec<TaskId>,
    /// Agents the runtime reported lost in this tick.
    pub lost: Vec<AgentId>,
}

/// An agent as the world sees it.
#[derive(Clone, Debug, PartialEq)]
struct Body {
    id: AgentId,
    tile: Tile,
    odometer: f64,
    /// Hunters: odometer at the last detection; gatherers and generalists: at the last gather.
    mark: f64,
    book: AgentBook,
    gathered_last_tick: Vec<TaskId>,
    /// Hunters: the task held.
    holding: Option<TaskId>,
    /// False once the runtime reported the agent lost: it is offered nothing and moves no more.
    alive: bool,
    /// The last tick whose step was applied (one step message per tick).
    stepped: Option<u32>,
    /// Gatherers: the tick it was lost, while its assigned tasks wait for it (recovery window).
    suspended_since: Option<u32>,
    /// Tasks to hand back in its next observation (it rejoined in time).
    recovered: Vec<AssignedTask>,
    /// The tick it was last lost in, and last rejoined in (for the report).
    lost_at: Option<u32>,
    rejoined_at: Option<u32>,
}

/// The bytes of one agent's body, for `Params::memory_estimate` (its vectors are short).
pub(crate) const BODY_BYTES: usize = std::mem::size_of::<Body>();

/// The world state machine.
#[derive(Debug)]
pub struct World {
    params: Params,
    grid: Arc<Grid>,
    discs: Arc<Discs>,
    rng: ChaCha8Rng,
    known: KnownMap,
    tasks: Vec<TaskRecord>,
    task_at: Vec<u32>,
    bodies: Vec<Body>,
    blacklist: Vec<BTreeSet<TaskId>>,
    board: Vec<Announcement>,
    hunter_reasoner: Reasoner,
    gatherer_reasoner: Reasoner,
    mission: MissionReport,
    board_wait_total: u64,
    spawn_queue: usize,
    tick: u32,
    /// Ticks at whose end the task-state invariant did not hold (0, or a bug).
    invariant_breaks: u32,
    /// Check the invariant at the end of every tick (`check_every_tick`).
    checking: bool,
    log: TickLog,
}

impl World {
    /// Build the grid, place the agents and the first tasks, all from the mission's seed.
    pub fn new(params: &Params) -> Result<World, WorldError> {
        let grid = Arc::new(build_grid(params)?);
        let discs = Arc::new(Discs::new(params));
        let mut rng = rng::stream(params.seed, Stream::World);
        let free = grid.free_tiles();
        if free.len() <= params.tasks as usize {
            return Err(WorldError::TooFewTiles {
                free: free.len(),
                tasks: params.tasks,
            });
        }
        let ids: Vec<AgentId> = match params.scheme {
            Scheme::HunterGatherer => (0..params.hunters)
                .map(AgentId::hunter)
                .chain((0..params.gatherers).map(AgentId::gatherer))
                .collect(),
            Scheme::SingleType => (0..params.generalists).map(AgentId::generalist).collect(),
        };
        let mut starts = match params.start {
            StartPlacement::Border => grid.border_tiles(),
            StartPlacement::Random => free.clone(),
        };
        if starts.is_empty() {
            starts = free.clone();
        }
        let mut pool = starts.clone();
        let bodies = ids
            .iter()
            .map(|&id| {
                if pool.is_empty() {
                    pool = starts.clone();
                }
                let tile = pool.swap_remove(rng.random_range(0..pool.len()));
                Body {
                    id,
                    tile,
                    odometer: 0.0,
                    mark: 0.0,
                    book: AgentBook::default(),
                    gathered_last_tick: Vec::new(),
                    holding: None,
                    alive: true,
                    stepped: None,
                    suspended_since: None,
                    recovered: Vec::new(),
                    lost_at: None,
                    rejoined_at: None,
                }
            })
            .collect();
        let forget = params.perpetual.then_some(params.forget_after);
        let mut world = World {
            hunter_reasoner: Reasoner::new(
                params.hunter_margins,
                params.reward_hunt,
                params.reward_extra,
            ),
            gatherer_reasoner: Reasoner::new(
                params.gatherer_margins,
                params.reward_gather,
                params.reward_extra,
            ),
            params: params.clone(),
            known: KnownMap::new(grid.len(), forget),
            task_at: vec![NO_TASK; grid.len()],
            grid,
            discs,
            rng,
            tasks: Vec::new(),
            bodies,
            blacklist: vec![BTreeSet::new(); params.hunters as usize],
            board: Vec::new(),
            mission: MissionReport {
                scheme: params.scheme.name().into(),
                seed: params.seed,
                ..MissionReport::default()
            },
            board_wait_total: 0,
            spawn_queue: 0,
            tick: 0,
            invariant_breaks: 0,
            checking: false,
            log: TickLog::default(),
        };
        for _ in 0..params.tasks {
            world.spawn();
        }
        world.mission.tasks_spawned = 0;
        Ok(world)
    }

    pub fn grid(&self) -> &Arc<Grid> {
        &self.grid
    }

    pub fn discs(&self) -> &Arc<Discs> {
        &self.discs
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn tick(&self) -> u32 {
        self.tick
    }

    pub fn tasks(&self) -> &[TaskRecord] {
        &self.tasks
    }

    /// The agents of the mission, in sender order.
    pub fn agents(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.bodies.iter().map(|b| b.id)
    }

    pub fn position(&self, id: AgentId) -> Option<Tile> {
        self.slot(id).map(|i| self.bodies[i].tile)
    }

    /// The board as posted in the last announce phase, in hunter order.
    pub fn board(&self) -> &[Announcement] {
        &self.board
    }

    /// What happened in the last tick (agreements, drops, gathers, spawns, losses).
    pub fn last_tick(&self) -> &TickLog {
        &self.log
    }

    /// The team's known map (what hunters have explored, with forgetting).
    pub fn known(&self) -> &KnownMap {
        &self.known
    }

    /// An agent's books so far (tasks, booked cost, distance, incentives).
    pub fn book(&self, id: AgentId) -> Option<&AgentBook> {
        self.slot(id).map(|i| &self.bodies[i].book)
    }

    /// False once the runtime reported the agent lost (None: no such agent).
    pub fn alive(&self, id: AgentId) -> Option<bool> {
        self.slot(id).map(|i| self.bodies[i].alive)
    }

    /// The mission's running counters (gathered, agreements, ...). The fields that `report`
    /// derives (ticks, gamma_t, cost_total, eta_t, distances, ...) are not filled in here.
    pub fn counters(&self) -> &MissionReport {
        &self.mission
    }

    /// True once a non-perpetual mission has gathered every task, or the last tick has passed.
    pub fn finished(&self) -> bool {
        self.tick >= self.params.iterations
            || (!self.params.perpetual && self.tasks.iter().all(|t| t.state == TaskState::Gathered))
    }

    fn slot(&self, id: AgentId) -> Option<usize> {
        let nh = self.params.hunters;
        let i = match (self.params.scheme, id.role) {
            (Scheme::HunterGatherer, Role::Hunter) if id.index < nh => id.index,
            (Scheme::HunterGatherer, Role::Gatherer) if id.index < self.params.gatherers => {
                nh + id.index
            }
            (Scheme::SingleType, Role::Generalist) if id.index < self.params.generalists => {
                id.index
            }
            _ => return None,
        };
        Some(i as usize)
    }

    /// Put a new hidden task on a uniformly random free tile that holds no task and is unknown
    /// to the team (any free task-less tile if none is unknown).
    fn spawn(&mut self) {
        let tick = self.tick;
        let ok = |w: &World, t: Tile, need_unknown: bool| {
            w.grid.is_free(t)
                && w.task_at[t as usize] == NO_TASK
                && (!need_unknown || !w.known.is_known(t, tick))
        };
        let n = self.grid.len() as u32;
        let mut chosen = None;
        // Rejection sampling is uniform over the accepted set; a bounded number of tries, then an
        // exact draw from the full candidate list.
        for _ in 0..64 {
            let t = self.rng.random_range(0..n);
            if ok(self, t, true) {
                chosen = Some(t);
                break;
            }
        }
        if chosen.is_none() {
            let mut cands: Vec<Tile> = (0..n).filter(|&t| ok(self, t, true)).collect();
            if cands.is_empty() {
                cands = (0..n).filter(|&t| ok(self, t, false)).collect();
            }
            if cands.is_empty() {
                return;
            }
            chosen = Some(cands[self.rng.random_range(0..cands.len())]);
        }
        let tile = chosen.expect("a tile was chosen");
        let id = self.tasks.len() as TaskId;
        self.tasks.push(TaskRecord {
            id,
            tile,
            state: TaskState::Hidden,
            spawned_tick: tick,
            hunt_cost: 0.0,
            share_gatherer: 0.0,
            assigned_odometer: 0.0,
        });
        self.task_at[tile as usize] = id;
        self.mission.tasks_spawned += 1;
        self.log.spawned.push(id);
    }

    /// Phase 1: sensing, the exclusive sensor's offers, and each agent's observation, in sender
    /// order.
    pub fn observe(&mut self) -> Vec<(AgentId, Observation)> {
        let tick = self.tick;
        self.board.clear();
        self.log = TickLog::default();
        for b in &self.bodies {
            let disc = self.discs.of(b.id.role);
            self.known.see_disc(&self.grid, disc, b.tile, tick);
        }
        let mut offered_now: BTreeSet<TaskId> = BTreeSet::new();
        let mut out = Vec::with_capacity(self.bodies.len());
        for i in 0..self.bodies.len() {
            let id = self.bodies[i].id;
            let offered = match id.role {
                Role::Hunter | Role::Generalist
                    if self.bodies[i].alive && self.bodies[i].holding.is_none() =>
                {
                    self.sight(i, &offered_now)
                }
                _ => None,
            };
            if let Some(s) = offered {
                offered_now.insert(s.task);
                let b = &mut self.bodies[i];
                let cost = b.odometer - b.mark;
                b.mark = b.odometer;
                b.holding = Some(s.task);
                let odometer = b.odometer;
                let t = &mut self.tasks[s.task as usize];
                t.hunt_cost = cost;
                t.state = match id.role {
                    Role::Hunter => TaskState::Held { hunter: id.index },
                    _ => {
                        t.assigned_odometer = odometer;
                        TaskState::Assigned { agent: id }
                    }
                };
            }
            let b = &mut self.bodies[i];
            out.push((
                id,
                Observation {
                    tick,
                    tile: b.tile,
                    odometer: b.odometer,
                    since_gather: if id.role == Role::Hunter {
                        0.0
                    } else {
                        b.odometer - b.mark
                    },
                    offered,
                    gathered: std::mem::take(&mut b.gathered_last_tick),
                    recovered: std::mem::take(&mut b.recovered),
                },
            ));
        }
        out
    }

    /// The nearest hidden task in agent `i`'s disc (ties: lower task id) that is not on its
    /// blacklist and was not offered to a lower-id agent this tick.
    fn sight(&self, i: usize, taken: &BTreeSet<TaskId>) -> Option<Sighting> {
        let b = &self.bodies[i];
        let disc = self.discs.of(b.id.role);
        let black = (b.id.role == Role::Hunter).then(|| &self.blacklist[b.id.index as usize]);
        let mut best: Option<(f64, TaskId, Tile)> = None;
        for t in disc.tiles(&self.grid, b.tile) {
            let task = self.task_at[t as usize];
            if task == NO_TASK
                || self.tasks[task as usize].state != TaskState::Hidden
                || taken.contains(&task)
            {
                continue;
            }
            if black.is_some_and(|bl| bl.contains(&task)) {
                continue;
            }
            let d = self.grid.euclid(b.tile, t);
            if best.is_none_or(|(bd, bt, _)| d < bd || (d == bd && task < bt)) {
                best = Some((d, task, t));
            }
        }
        best.map(|(_, task, tile)| Sighting { task, tile })
    }

    /// Phase 2: a hunter's announcement (the world keeps the board for the books and observers).
    pub fn handle_announcement(&mut self, a: &Announcement) -> Result<(), ProtocolError> {
        let ok = self
            .slot(AgentId::hunter(a.hunter))
            .is_some_and(|i| self.bodies[i].holding == Some(a.task))
            && self
                .tasks
                .get(a.task as usize)
                .is_some_and(|t| t.tile == a.tile);
        if !ok {
            return self.refuse(ProtocolError::StaleTask {
                what: "announcement",
                task: a.task,
            });
        }
        self.board.push(*a);
        Ok(())
    }

    /// Phase 2: a hunter gives its task up; it becomes hidden again, and that hunter will not be
    /// offered it again.
    pub fn handle_drop(&mut self, d: &Drop) -> Result<(), ProtocolError> {
        let Some(i) = self.slot(AgentId::hunter(d.hunter)) else {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "drop",
                agent: AgentId::hunter(d.hunter),
            });
        };
        if self.bodies[i].holding != Some(d.task) {
            return self.refuse(ProtocolError::StaleTask {
                what: "drop",
                task: d.task,
            });
        }
        self.bodies[i].holding = None;
        self.tasks[d.task as usize].state = TaskState::Hidden;
        self.blacklist[d.hunter as usize].insert(d.task);
        self.mission.dropped_tasks += 1;
        self.log.drops.push(*d);
        match d.reason {
            DropReason::Unprofitable => self.mission.dropped_unprofitable += 1,
            DropReason::Patience => self.mission.dropped_patience += 1,
        }
        Ok(())
    }

    /// Phase 4: how a hunter's negotiation ended; an agreement assigns the task.
    pub fn handle_report(&mut self, r: &NegotiationReport) -> Result<(), ProtocolError> {
        let Some(hi) = self.slot(AgentId::hunter(r.hunter)) else {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "report",
                agent: AgentId::hunter(r.hunter),
            });
        };
        if self.bodies[hi].holding != Some(r.task) {
            return self.refuse(ProtocolError::StaleTask {
                what: "negotiation report",
                task: r.task,
            });
        }
        if let Some(a) = &r.agreement {
            if self.slot(AgentId::gatherer(a.gatherer)).is_none() {
                return self.refuse(ProtocolError::UnknownAgent {
                    what: "agreement",
                    agent: AgentId::gatherer(a.gatherer),
                });
            }
            // Each share in [0, 1], and together all of I_ex (SPEC section 4: P^h + P^g = 1).
            let shares_ok = [a.share_hunter, a.share_gatherer]
                .iter()
                .all(|s| s.is_finite() && (0.0..=1.0).contains(s))
                && (a.share_hunter + a.share_gatherer - 1.0).abs() <= SHARE_SUM_TOLERANCE;
            if !shares_ok {
                return self.refuse(ProtocolError::BadShare {
                    what: "agreement",
                    value: a.share_hunter,
                });
            }
            if a.task != r.task || a.hunter != r.hunter || !r.participants.contains(&a.gatherer) {
                return self.refuse(ProtocolError::BadAgreement { task: a.task });
            }
        }
        match r.kind {
            NegotiationKind::Bargain => self.mission.bargains += 1,
            NegotiationKind::Auction => self.mission.auctions += 1,
        }
        self.mission.offers_sent += r.offers_sent as u32;
        self.mission.rejected_offers += r.offers_rejected as u32;
        let Some(a) = r.agreement else {
            if r.kind == NegotiationKind::Auction {
                self.mission.failed_auctions += 1;
            }
            return Ok(());
        };
        let gi = self
            .slot(AgentId::gatherer(a.gatherer))
            .expect("checked above");
        if !self.bodies[gi].alive {
            // A negotiation with a lost party ends without agreement; the hunter believes it
            // sold the task, so the task goes back to hidden rather than stay held by nobody.
            self.bodies[hi].holding = None;
            self.tasks[a.task as usize].state = TaskState::Hidden;
            self.mission.tasks_returned += 1;
            return Ok(());
        }
        let odometer = self.bodies[gi].odometer;
        let task = &mut self.tasks[a.task as usize];
        task.state = TaskState::Assigned {
            agent: AgentId::gatherer(a.gatherer),
        };
        task.share_gatherer = a.share_gatherer;
        task.assigned_odometer = odometer;
        let hunt_cost = task.hunt_cost;
        let first_posted = self
            .board
            .iter()
            .find(|p| p.task == a.task)
            .map_or(self.tick, |p| p.first_posted);
        let wait = self.tick - first_posted.min(self.tick);
        self.board_wait_total += wait as u64;
        self.mission.board_wait_max = self.mission.board_wait_max.max(wait);
        self.mission.agreements += 1;
        self.log.agreements.push(a);
        let reasoner = self.hunter_reasoner;
        let h = &mut self.bodies[hi];
        h.holding = None;
        h.book.tasks += 1;
        h.book.cost += hunt_cost;
        h.book.incentive += reasoner.earned(a.share_hunter);
        h.book.utility += reasoner.utility(a.share_hunter, hunt_cost);
        Ok(())
    }

    fn refuse(&mut self, e: ProtocolError) -> Result<(), ProtocolError> {
        self.mission.invalid_messages += 1;
        Err(e)
    }

    /// The runtime lost an agent (it died or stopped answering): it is offered nothing and
    /// moves no more; the task a hunter held and a generalist's claim go back to `hidden` at
    /// once (SPEC section 8). A gatherer's assigned tasks wait `recovery_window` ticks for it
    /// to rejoin, then go back to `hidden` too (at once with a window of 0). Returns the tasks
    /// returned now. Calling it again does nothing.
    pub fn handle_agent_lost(&mut self, id: AgentId) -> Vec<TaskId> {
        let Some(i) = self.slot(id) else {
            return Vec::new();
        };
        if !self.bodies[i].alive {
            return Vec::new();
        }
        let b = &mut self.bodies[i];
        b.alive = false;
        b.lost_at = Some(self.tick);
        b.holding = None;
        b.recovered.clear();
        self.mission.agents_lost += 1;
        self.log.lost.push(id);
        if id.role == Role::Gatherer && self.params.recovery_window > 0 {
            b.suspended_since = Some(self.tick);
            return Vec::new();
        }
        self.return_tasks(id)
    }

    /// Every task held by, assigned to or claimed by `id` goes back to `hidden`.
    fn return_tasks(&mut self, id: AgentId) -> Vec<TaskId> {
        let mut returned = Vec::new();
        for t in &mut self.tasks {
            let theirs = match t.state {
                TaskState::Held { hunter } => id == AgentId::hunter(hunter),
                TaskState::Assigned { agent } => agent == id,
                _ => false,
            };
            if theirs {
                t.state = TaskState::Hidden;
                returned.push(t.id);
            }
        }
        self.mission.tasks_returned += returned.len() as u32;
        returned
    }

    /// A lost agent is back (restarted, or resumed after it was given up on) with a fresh
    /// state, from the next observation on. A gatherer back within the recovery window gets
    /// the tasks still assigned to it in that observation (`Observation::recovered`). Returns
    /// those tasks; refused for an agent that is not lost.
    pub fn handle_agent_rejoined(&mut self, id: AgentId) -> Result<Vec<TaskId>, ProtocolError> {
        let Some(i) = self.slot(id) else {
            return self
                .refuse(ProtocolError::UnknownAgent {
                    what: "rejoin",
                    agent: id,
                })
                .map(|_| Vec::new());
        };
        if self.bodies[i].alive {
            return self
                .refuse(ProtocolError::NotLost { agent: id })
                .map(|_| Vec::new());
        }
        let recovered: Vec<AssignedTask> = self
            .tasks
            .iter()
            .filter(|t| t.state == TaskState::Assigned { agent: id })
            .map(|t| AssignedTask {
                task: t.id,
                tile: t.tile,
                share: t.share_gatherer,
                agreed_odometer: t.assigned_odometer,
            })
            .collect();
        let b = &mut self.bodies[i];
        b.alive = true;
        b.rejoined_at = Some(self.tick);
        b.stepped = None;
        b.suspended_since = None;
        b.gathered_last_tick.clear();
        b.recovered = recovered;
        self.mission.agents_rejoined += 1;
        self.mission.tasks_recovered += b.recovered.len() as u32;
        Ok(b.recovered.iter().map(|r| r.task).collect())
    }

    /// Check the task-state invariant at the end of every tick and count the ticks it fails
    /// (`tasks.invariant_breaks` in the report). Off by default: it costs about 15% of an
    /// in-process mission, which experiments do not pay; `hgmp run` (both transports) and the
    /// world process turn it on.
    pub fn check_every_tick(&mut self, on: bool) {
        self.checking = on;
    }

    /// Whether the runtime reported `id` lost and it has not rejoined.
    pub fn is_lost(&self, id: AgentId) -> bool {
        self.slot(id).is_some_and(|i| !self.bodies[i].alive)
    }

    /// Lost gatherers whose recovery window ends this tick: their tasks go back to `hidden`.
    fn expire_windows(&mut self) {
        let (tick, window) = (self.tick, self.params.recovery_window);
        let expired: Vec<AgentId> = self
            .bodies
            .iter_mut()
            .filter(|b| b.suspended_since.is_some_and(|t| tick >= t + window))
            .map(|b| {
                b.suspended_since = None;
                b.id
            })
            .collect();
        for id in expired {
            self.return_tasks(id);
        }
    }

    /// Phase 5: apply an agent's steps. An illegal step (not adjacent, blocked, beyond the
    /// agent's speed) ends the move there and is refused. Gatherers and generalists gather an
    /// assigned task of theirs when they stand on it.
    pub fn handle_step(&mut self, id: AgentId, step: &Step) -> Result<(), ProtocolError> {
        let Some(i) = self.slot(id) else {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "step",
                agent: id,
            });
        };
        let speed = match id.role {
            Role::Hunter => self.params.speed_hunter,
            Role::Gatherer => self.params.speed_gatherer,
            Role::Generalist => self.params.speed_generalist,
        } as usize;
        if !self.bodies[i].alive {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "step of a lost agent",
                agent: id,
            });
        }
        if self.bodies[i].stepped == Some(self.tick) {
            return self.refuse(ProtocolError::Duplicate { from: id });
        }
        self.bodies[i].stepped = Some(self.tick);
        let holding = id.role == Role::Hunter && self.bodies[i].holding.is_some();
        self.try_gather(i);
        let mut refused = None;
        for (k, &t) in step.tiles.iter().enumerate() {
            let cost = if k < speed && !holding {
                self.grid.step_cost(self.bodies[i].tile, t)
            } else {
                None
            };
            let Some(cost) = cost else {
                refused = Some(ProtocolError::IllegalStep {
                    agent: id,
                    from: self.bodies[i].tile,
                    to: t,
                });
                break;
            };
            let b = &mut self.bodies[i];
            b.tile = t;
            b.odometer += cost;
            b.book.distance += cost;
            self.try_gather(i);
        }
        match refused {
            Some(e) => self.refuse(e),
            None => Ok(()),
        }
    }

    fn try_gather(&mut self, i: usize) {
        let b = &self.bodies[i];
        if b.id.role == Role::Hunter {
            return;
        }
        let task = self.task_at[b.tile as usize];
        if task == NO_TASK
            || self.tasks[task as usize].state != (TaskState::Assigned { agent: b.id })
        {
            return;
        }
        let t = &mut self.tasks[task as usize];
        t.state = TaskState::Gathered;
        self.task_at[t.tile as usize] = NO_TASK;
        let b = &mut self.bodies[i];
        let leg = b.odometer - b.mark;
        let cost = match (b.id.role, self.params.gatherer_cost_model) {
            (Role::Gatherer, CostModel::Cumulative) => b.odometer - t.assigned_odometer,
            _ => leg,
        };
        b.mark = b.odometer;
        b.book.tasks += 1;
        b.gathered_last_tick.push(task);
        self.log.gathered.push((b.id, task));
        if b.id.role == Role::Gatherer {
            let r = self.gatherer_reasoner;
            b.book.cost += cost;
            b.book.incentive += r.earned(t.share_gatherer);
            b.book.utility += r.utility(t.share_gatherer, cost);
        } else {
            b.holding = None;
        }
        self.mission.gathered += 1;
        self.spawn_queue += 1;
    }

    /// Phase 5 ends: respawn what was gathered, record eta_t, advance the tick.
    pub fn end_tick(&mut self) {
        if self.params.perpetual {
            for _ in 0..std::mem::take(&mut self.spawn_queue) {
                self.spawn();
            }
        }
        self.spawn_queue = 0;
        self.expire_windows();
        if self.checking && self.check_invariant().is_err() {
            self.invariant_breaks += 1;
        }
        let (gamma, cost) = self.totals();
        self.mission.eta_t_per_tick.push(effectiveness(gamma, cost));
        self.tick += 1;
    }

    /// gamma_t and C_t so far.
    fn totals(&self) -> (u32, f64) {
        let (mut ch, mut cg, mut gamma) = (0.0, 0.0, 0);
        for b in &self.bodies {
            match b.id.role {
                Role::Hunter => ch += b.book.cost,
                Role::Gatherer => {
                    cg += b.book.cost;
                    gamma += b.book.tasks;
                }
                Role::Generalist => {
                    cg += b.book.distance;
                    gamma += b.book.tasks;
                }
            }
        }
        (
            gamma,
            self.params.rho_hunter * ch + self.params.rho_gatherer * cg,
        )
    }

    /// A digest of the world state (tick, positions, odometers, holds, task states): two runs
    /// that agree on every tick's digest took the same course. FNV-1a, stable across platforms.
    pub fn digest(&self) -> u64 {
        let mut h = Fnv(0xcbf2_9ce4_8422_2325);
        h.u64(self.tick as u64);
        for b in &self.bodies {
            h.u64(b.tile as u64);
            h.u64(b.odometer.to_bits());
            h.u64(b.holding.map_or(u64::MAX, |t| t as u64));
            h.u64(b.book.tasks as u64);
        }
        for t in &self.tasks {
            h.u64(t.tile as u64);
            h.u64(match t.state {
                TaskState::Hidden => 0,
                TaskState::Held { hunter } => 1 << 32 | hunter as u64,
                TaskState::Assigned { agent } => {
                    2 << 32 | (agent.role as u64) << 24 | agent.index as u64
                }
                TaskState::Gathered => 3 << 32,
            });
        }
        h.0
    }

    /// Check the task-state invariant; the description of the first violation if any.
    pub fn check_invariant(&self) -> Result<(), String> {
        let mut live = 0;
        for t in &self.tasks {
            let at = self.task_at[t.tile as usize];
            match t.state {
                TaskState::Gathered => {
                    if at == t.id {
                        return Err(format!(
                            "gathered task {} still occupies tile {}",
                            t.id, t.tile
                        ));
                    }
                    continue;
                }
                _ if at != t.id => {
                    return Err(format!("task {} is not on its tile {}", t.id, t.tile));
                }
                TaskState::Held { .. } | TaskState::Assigned { .. } => {
                    let holder = match t.state {
                        TaskState::Held { hunter } => Some(AgentId::hunter(hunter)),
                        TaskState::Assigned { agent } if agent.role == Role::Generalist => {
                            Some(agent)
                        }
                        _ => None,
                    };
                    if let Some(a) = holder
                        && self.slot(a).map(|i| self.bodies[i].holding) != Some(Some(t.id))
                    {
                        return Err(format!(
                            "task {} is {:?}, but {a} does not hold it",
                            t.id, t.state
                        ));
                    }
                }
                _ => {}
            }
            live += 1;
        }
        for b in &self.bodies {
            if let Some(task) = b.holding {
                let expected = match b.id.role {
                    Role::Hunter => TaskState::Held { hunter: b.id.index },
                    _ => TaskState::Assigned { agent: b.id },
                };
                if self.tasks[task as usize].state != expected {
                    return Err(format!(
                        "{} holds task {task}, whose state is {:?}",
                        b.id, self.tasks[task as usize].state
                    ));
                }
            }
        }
        if self.params.perpetual && live != self.params.tasks as usize && self.spawn_queue == 0 {
            return Err(format!(
                "{live} tasks exist, expected {}",
                self.params.tasks
            ));
        }
        Ok(())
    }

    /// The mission's report so far.
    pub fn report(&self) -> Report {
        let p = &self.params;
        let (gamma, cost_total) = self.totals();
        let mut m = self.mission.clone();
        m.ticks = self.tick;
        m.gamma_t = gamma;
        m.cost_total = cost_total;
        m.eta_t = effectiveness(gamma, cost_total);
        m.board_wait_mean = if m.agreements == 0 {
            0.0
        } else {
            self.board_wait_total as f64 / m.agreements as f64
        };
        let tau_max = p.iterations as f64;
        let mut agents = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            let (cost, unattributed) = match b.id.role {
                Role::Hunter => (b.book.cost, b.book.distance - b.book.cost),
                Role::Gatherer => (b.book.cost, b.odometer - b.mark),
                Role::Generalist => (b.book.distance, 0.0),
            };
            match b.id.role {
                Role::Hunter => {
                    m.distance_hunters += b.book.distance;
                    m.unattributed_hunter_distance += unattributed;
                    m.incentive_hunters += b.book.incentive;
                }
                Role::Gatherer => {
                    m.distance_gatherers += b.book.distance;
                    m.incentive_gatherers += b.book.incentive;
                }
                Role::Generalist => m.distance_generalists += b.book.distance,
            }
            agents.push(AgentReport {
                role: b.id.role,
                id: b.id.index,
                tasks: b.book.tasks,
                cost,
                eta: effectiveness(b.book.tasks, cost),
                distance: b.book.distance,
                unattributed,
                incentive: b.book.incentive,
                utility: b.book.utility,
                authors_score: if b.book.distance > 0.0 {
                    tau_max / b.book.distance * b.book.tasks as f64
                } else {
                    0.0
                },
                alive: b.alive,
                lost_at: b.lost_at,
                rejoined_at: b.rejoined_at,
            });
        }
        let ratio = if p.rho_gatherer > 0.0 {
            p.rho_hunter / p.rho_gatherer
        } else {
            0.0
        };
        let (nh, ng, ch, cg) = match p.scheme {
            Scheme::HunterGatherer => (
                p.hunters,
                p.gatherers,
                m.distance_hunters,
                m.distance_gatherers,
            ),
            Scheme::SingleType => (0, p.generalists, 0.0, m.distance_generalists),
        };
        let denom = (ratio * nh as f64 + ng as f64) * tau_max;
        m.authors_score = if denom > 0.0 {
            (1.0 - (cg + ratio * ch) / denom) * gamma as f64
        } else {
            0.0
        };
        let tasks = self.tally();
        Report {
            mission: m,
            agents,
            tasks,
            faults: Default::default(),
            complete: self.finished(),
            degraded: Vec::new(),
        }
    }

    /// Where every task is, and how many are lost or counted twice.
    pub fn tally(&self) -> TaskTally {
        let mut t = TaskTally {
            total: self.tasks.len() as u32,
            ..TaskTally::default()
        };
        let mut holders = vec![0u32; self.tasks.len()];
        for b in &self.bodies {
            if let Some(task) = b.holding
                && let Some(h) = holders.get_mut(task as usize)
            {
                *h += 1;
            }
        }
        for task in &self.tasks {
            let on_tile = self.task_at[task.tile as usize] == task.id;
            let valid = match task.state {
                TaskState::Hidden => {
                    t.hidden += 1;
                    on_tile
                }
                TaskState::Held { hunter } => {
                    t.held += 1;
                    on_tile
                        && self
                            .slot(AgentId::hunter(hunter))
                            .is_some_and(|i| self.bodies[i].holding == Some(task.id))
                }
                TaskState::Assigned { agent } => {
                    t.assigned += 1;
                    on_tile
                        && self.slot(agent).is_some_and(|i| {
                            let b = &self.bodies[i];
                            let holds =
                                agent.role != Role::Generalist || b.holding == Some(task.id);
                            holds && (b.alive || b.suspended_since.is_some())
                        })
                }
                TaskState::Gathered => {
                    t.gathered += 1;
                    !on_tile
                }
            };
            if !valid {
                t.lost += 1;
            }
            if holders[task.id as usize] > 1 {
                t.duplicated += holders[task.id as usize] - 1;
            }
        }
        t.duplicated += self.mission.gathered.saturating_sub(t.gathered);
        t.invariant_breaks = self.invariant_breaks;
        t
    }
}

/// The mission's grid: the obstacles of the parameters, restricted to the largest connected
/// free region so that every free tile is reachable.
pub fn build_grid(params: &Params) -> Result<Grid, WorldError> {
    let (w, h) = (params.grid_width, params.grid_height);
    let n = (w as usize) * (h as usize);
    let blocked = match &params.obstacles {
        Obstacles::None => return Ok(Grid::open(w, h, params.connectivity)),
        Obstacles::Random { density } => {
            let mut rng = rng::stream(params.seed, Stream::Map);
            (0..n).map(|_| rng.random::<f64>() < *density).collect()
        }
        Obstacles::Map { blocked, .. } => {
            if blocked.len() != n {
                return Err(WorldError::MapSize {
                    got_w: 0,
                    got_h: 0,
                    want_w: w,
                    want_h: h,
                });
            }
            blocked.clone()
        }
    };
    Ok(search::largest_region(&Grid::new(
        w,
        h,
        blocked,
        params.connectivity,
    )))
}

struct Fnv(u64);

impl Fnv {
    fn u64(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}
