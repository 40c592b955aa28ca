//! The world (SPEC section 2): the truth about tiles, tasks and positions; the exclusive sensor;
//! the books. It takes what agents report phase by phase, checks it against its own state, and
//! keeps the task-state invariant: every task is `hidden`, `held`, `assigned` or `gathered`,
//! never lost, never twice.
//!
//! Call order within a tick: `observe` (phase 1); `handle_share`, `handle_announcement`,
//! `handle_drop` (phase 2); `handle_report` (phase 4); `handle_step` for every agent, then
//! `end_tick` (phase 5). Each batch in sender order.

use crate::agents::reasoning::Reasoner;
use crate::ground::error::ProtocolError;
use crate::ground::grid::{Grid, GridError, Tile};
use crate::ground::ids::{AgentId, Role, TaskId};
use crate::ground::messages::{
    Agreement, Announcement, AssignedTask, Drop, DropReason, NegotiationKind, NegotiationReport,
    Observation, Settlement, Sighting, Step,
};
use crate::ground::params::{CostModel, Params, Scheme, StartPlacement, TaskRoute};
use crate::ground::rng::{self, Stream};
use crate::maps::known_map::Discs;
use crate::maps::known_map::KnownMap;
use crate::maps::mission_grid::mission_grid;
use crate::mission::metrics::{
    AgentBook, AgentReport, AllocationReport, FaultLog, MissionReport, Report, TaskTally,
    effectiveness,
};
use rand::RngExt;
use rand::rngs::ChaCha8Rng;
use serde::Serialize;
use std::collections::BTreeSet;
use std::sync::Arc;
use thiserror::Error;

mod books;
mod claims;
mod faults;
mod notary;
mod planner;
mod rules;
mod sensing;

pub use faults::{Noticed, TickEvent};
pub use planner::assign;

use crate::ground::wire::Fnv;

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
    #[error(transparent)]
    Grid(#[from] GridError),
}

/// The mission's grid ([`mission_grid`]), as [`World::new`] builds it: every process of a
/// mission builds the same one.
pub fn build_grid(params: &Params) -> Result<Grid, WorldError> {
    Ok(mission_grid(params)?)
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
    /// What faults, restarts and the runtime did to agents in this tick, in order.
    pub events: Vec<TickEvent>,
}

impl TickLog {
    /// Empty, keeping the buffers.
    fn clear(&mut self) {
        let TickLog {
            agreements,
            drops,
            gathered,
            spawned,
            lost,
            events,
        } = self;
        agreements.clear();
        drops.clear();
        gathered.clear();
        spawned.clear();
        lost.clear();
        events.clear();
    }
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
    /// Absent (stopped or silent by a fault): it takes no part, keeps its tasks, and is offered
    /// nothing, until it is back.
    absent: bool,
    /// The last tick whose step was applied (one step message per tick).
    stepped: Option<u32>,
    /// Gatherers: the tick it was lost, while its assigned tasks wait for it (recovery window).
    suspended_since: Option<u32>,
    /// Tasks to hand back in its next observation (it rejoined in time).
    recovered: Vec<AssignedTask>,
    /// The tick it was last lost in, and last rejoined in (for the report).
    lost_at: Option<u32>,
    rejoined_at: Option<u32>,
    /// The world's word on agreements it reported, for its next observation (SPEC section 12).
    settled: Vec<Settlement>,
    /// Tasks the central planner assigned to it this tick, for this tick's observation.
    assigned: Vec<AssignedTask>,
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
    /// The tick `log` is about (it is emptied when the next tick's first event comes).
    log_tick: Option<u32>,
    /// The faults played, the losses and the rejoins so far (the report's `faults`).
    fault_log: FaultLog,
    /// Agreements reported by one party, waiting for the other (imperfect networks).
    notary: notary::Notary,
    /// The agents' counts of negotiation messages, summed.
    comms: crate::ground::comms::Tally,
    /// Agreements the notary voided.
    voided: u32,
    /// The counts of the report's `allocation` section.
    allocation: AllocationReport,
    /// The central planner's state (`allocator = "central"`).
    planner: Option<planner::Planner>,
}

impl World {
    /// Build the grid, place the agents and the first tasks, all from the mission's seed.
    pub fn new(params: &Params) -> Result<World, WorldError> {
        let grid = Arc::new(build_grid(params)?);
        let discs = Arc::new(Discs::new(params));
        let mut rng = rng::stream(params.seed, Stream::World);
        let free = grid.free_count();
        if free <= params.tasks as usize {
            return Err(WorldError::TooFewTiles {
                free,
                tasks: params.tasks,
            });
        }
        let ids = params.agents();
        let mut starts = match params.start {
            StartPlacement::Border => grid.border_tiles(),
            StartPlacement::Random => grid.free_tiles(),
        };
        if starts.is_empty() {
            starts = grid.free_tiles();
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
                    absent: false,
                    stepped: None,
                    suspended_since: None,
                    recovered: Vec::new(),
                    lost_at: None,
                    rejoined_at: None,
                    settled: Vec::new(),
                    assigned: Vec::new(),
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
            log_tick: None,
            fault_log: FaultLog::default(),
            notary: notary::Notary::default(),
            comms: crate::ground::comms::Tally::default(),
            voided: 0,
            allocation: AllocationReport::default(),
            planner: None,
        };
        if params.scheme == Scheme::HunterGatherer && params.route() == TaskRoute::Planner {
            world.planner = Some(planner::Planner::new(&world.grid));
        }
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

    /// Whether the agent is absent (stopped or silent by a fault; None: no such agent).
    pub fn absent(&self, id: AgentId) -> Option<bool> {
        self.slot(id).map(|i| self.bodies[i].absent)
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
        self.params.slot_of(id).map(|s| s as usize)
    }

    /// The log, emptied first if it still holds an earlier tick's events: the first event of
    /// a tick may come before its phase 1 (a fault at its start).
    fn start_log(&mut self) -> &mut TickLog {
        if self.log_tick != Some(self.tick) {
            self.log.clear();
            self.log_tick = Some(self.tick);
        }
        &mut self.log
    }
}
