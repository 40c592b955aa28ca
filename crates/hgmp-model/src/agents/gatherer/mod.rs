//! The gatherer (SPEC section 6, the paper's Algorithms 2 and 4): a plan of up to q_max tasks
//! ordered into a path, ChoosePartner over the board, answers to offers and bid requests, and one
//! step per tick along the path.
//!
//! Call order within a tick: `handle_observation` (phase 1); `poll_share` (phase 2);
//! `handle_board` then `poll_readiness` (phase 3); `handle_request` for each request, then
//! `end_negotiation` (phase 4); `poll_step` (phase 5).

use crate::agents::link::Link;
use crate::agents::ordering::{Orderer, Route};
use crate::agents::reasoning::{MarginState, ProfitInterval, Reasoner};
use crate::ground::comms::BoardScope;
use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::AgentId;
use crate::ground::messages::{Announcement, Claim, MapShare, Observation, Readiness, Step};
use crate::ground::messages::{PeerMessage, Settlement};
use crate::ground::params::{CostModel, IdleBehaviour, Params, PlanOrdering, TaskRoute};
use crate::maps::distance::Distances;
use allocate::{HeldPeer, Plugged};
use refusals::Refusals;
use serde::Serialize;
use std::sync::Arc;

/// A task in the plan Upsilon, with its agreed share of I_ex.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PlanEntry {
    pub task: u32,
    pub tile: Tile,
    pub share: f64,
    /// The gatherer's odometer when the task was agreed (for the cumulative cost model).
    pub agreed_odometer: f64,
}

/// The task chosen in phase 3 and the plan it would make.
#[derive(Clone, Debug, PartialEq)]
struct Candidate {
    hunter: u32,
    task: u32,
    tile: Tile,
    /// The tick it was chosen in (its plan is that tick's).
    tick: u32,
    interval: ProfitInterval,
    /// Upsilon plus the candidate, in the order of Gamma'.
    plan: Vec<PlanEntry>,
    /// The sequential single-item auction's bid: the path length the candidate adds.
    marginal: f64,
}

/// Where the gatherer is in this tick's negotiation, named for what it awaits.
#[derive(Clone, Debug, PartialEq)]
enum Negotiation {
    /// No readiness sent this tick.
    Idle,
    /// Readiness sent (or an offer rejected) in tick `since`: an offer or a bid request may come.
    AwaitingHunter { c: Candidate, since: u32 },
    /// Bid placed in tick `since`: an award or a regret will come.
    AwaitingAward { c: Candidate, since: u32 },
    /// This tick's negotiation is over (agreement or not).
    Done,
}

/// One gatherer's state machine.
#[derive(Debug)]
pub struct Gatherer {
    id: u32,
    gatherers: u32,
    /// How tasks reach it (the allocator's route).
    route: TaskRoute,
    /// Its gatherer-side allocator (`TaskRoute::Claims`).
    allocator: Plugged,
    /// The world's word on its claims, for the allocator's next turn.
    claims_settled: Vec<Settlement>,
    /// Peer messages on their way to it, and those it sent this tick.
    peer_in: Vec<HeldPeer>,
    peer_order: u32,
    peer_out: Vec<PeerMessage>,
    reasoner: Reasoner,
    queue: usize,
    ordering: PlanOrdering,
    cost_model: CostModel,
    idle: IdleBehaviour,
    speed: u32,
    grid: Arc<Grid>,
    distances: Distances,
    tile: Tile,
    odometer: f64,
    since_gather: f64,
    /// Upsilon, in the order of the path Gamma.
    plan: Vec<PlanEntry>,
    negotiation: Negotiation,
    readiness: Option<Readiness>,
    /// The oldest task on the board (for `gatherer.idle = "toward_board"`).
    oldest_on_board: Option<Tile>,
    /// Its end of the negotiation network (SPEC section 12).
    link: Link,
    /// The agreement made this tick, for the world as notary (imperfect networks).
    claim: Option<Claim>,
    tick: u32,
    /// Buffers of the phase 3 choice, reused from tick to tick (they hold nothing between calls).
    scratch: Scratch,
    /// Announcements ChoosePartner refused in the gatherer's present state.
    refusals: Refusals,
}

/// What ChoosePartner and the plan's ordering work in, kept so that they allocate nothing once
/// warm: the board's waiting announcements (indices, in trying order), the tiles whose distance
/// fields stay cached, the plan with a candidate, the distances, the route and its costs.
#[derive(Clone, Debug)]
struct Scratch {
    waiting: Vec<usize>,
    keep: Vec<Tile>,
    all: Vec<PlanEntry>,
    from_start: Vec<f64>,
    between: Vec<f64>,
    orderer: Orderer,
    route: Route,
    costs: Vec<f64>,
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch {
            waiting: Vec::new(),
            keep: Vec::new(),
            all: Vec::new(),
            from_start: Vec::new(),
            between: Vec::new(),
            orderer: Orderer::default(),
            route: Route::empty(),
            costs: Vec::new(),
        }
    }
}

impl Gatherer {
    pub fn new(id: u32, params: &Params, grid: Arc<Grid>) -> Self {
        Gatherer {
            id,
            gatherers: params.gatherers,
            route: params.route(),
            allocator: Plugged::default(),
            claims_settled: Vec::new(),
            peer_in: Vec::new(),
            peer_order: 0,
            peer_out: Vec::new(),
            reasoner: Reasoner::new(
                params.gatherer_margins,
                params.reward_gather,
                params.reward_extra,
            ),
            queue: params.gatherer_queue as usize,
            ordering: params.gatherer_ordering,
            cost_model: params.gatherer_cost_model,
            idle: params.gatherer_idle,
            speed: params.speed_gatherer,
            distances: Distances::new(&grid),
            grid,
            tile: 0,
            odometer: 0.0,
            since_gather: 0.0,
            plan: Vec::new(),
            negotiation: Negotiation::Idle,
            readiness: None,
            oldest_on_board: None,
            link: Link::new(AgentId::gatherer(id), params),
            claim: None,
            tick: 0,
            scratch: Scratch::default(),
            refusals: Refusals::default(),
        }
    }

    /// Its end of the negotiation network: this tick's message counts.
    pub fn link(&self) -> &Link {
        &self.link
    }

    pub fn id(&self) -> u32 {
        self.id
    }

    pub fn tile(&self) -> Tile {
        self.tile
    }

    /// Upsilon in path order.
    pub fn plan(&self) -> &[PlanEntry] {
        &self.plan
    }

    /// Phase 1: position, odometer, and the tasks gathered in the last move.
    pub fn handle_observation(&mut self, obs: &Observation) {
        self.tile = obs.tile;
        self.odometer = obs.odometer;
        self.since_gather = obs.since_gather;
        self.plan.retain(|e| !obs.gathered.contains(&e.task));
        self.tick = obs.tick;
        self.link.begin_tick(obs.tick);
        self.claim = None;
        // A conversation may span ticks on an imperfect network; on a perfect one it always
        // ends within the tick.
        if self.link.perfect() || matches!(self.negotiation, Negotiation::Done) {
            self.negotiation = Negotiation::Idle;
        }
        self.readiness = None;
        let voided: Vec<u32> = obs
            .settled
            .iter()
            .filter(|s| !s.agreed)
            .map(|s| s.task)
            .collect();
        let replan = !voided.is_empty() && self.plan.iter().any(|e| voided.contains(&e.task));
        self.plan.retain(|e| !voided.contains(&e.task));
        if self.route == TaskRoute::Claims {
            self.claims_settled.clear();
            self.claims_settled.extend_from_slice(&obs.settled);
            self.peer_out.clear();
        }
        if !obs.assigned.is_empty() {
            self.take_assigned(&obs.assigned);
        }
        if replan || !obs.recovered.is_empty() {
            // Back after a fault, within the recovery window: the tasks the world still has
            // assigned to this gatherer rejoin its plan, in the order of a new path.
            for r in &obs.recovered {
                if !self.plan.iter().any(|e| e.task == r.task) {
                    self.plan.push(PlanEntry {
                        task: r.task,
                        tile: r.tile,
                        share: r.share,
                        agreed_odometer: r.agreed_odometer,
                    });
                }
            }
            let entries = std::mem::take(&mut self.plan);
            self.route(&entries);
            self.plan = self
                .scratch
                .route
                .order
                .iter()
                .map(|&i| entries[i])
                .collect();
        }
    }

    /// Phase 2: where this gatherer sensed (its own tile by default).
    pub fn poll_share(&self) -> MapShare {
        MapShare {
            from: AgentId::gatherer(self.id),
            tile: self.tile,
            target: None,
        }
    }

    /// Phase 3: where another agent stands this tick (its map share).
    pub fn handle_share(&mut self, share: &MapShare) {
        self.link.note_share(share);
    }

    /// Phase 3: ChoosePartner (Algorithm 2) over the board, which the caller hands over in
    /// hunter order. Waiting hunters are tried oldest announcement first (ties: lower hunter id).
    /// On an imperfect network a gatherer still in a conversation chooses nobody; one whose
    /// hunter went silent for the timeout is free again.
    pub fn handle_board(&mut self, board: &[Announcement]) {
        let in_range = self.link.comms().board == BoardScope::InRange;
        let (link, tile) = (&self.link, self.tile);
        let mut waiting = std::mem::take(&mut self.scratch.waiting);
        waiting.clear();
        waiting.extend(
            board
                .iter()
                .enumerate()
                .filter(|(_, a)| self.grid.contains(a.tile))
                .filter(|(_, a)| !in_range || link.reaches(tile, AgentId::hunter(a.hunter)))
                .map(|(i, _)| i),
        );
        // Stable, as the sort of the announcements themselves was.
        waiting.sort_by_key(|&i| (board[i].first_posted, board[i].hunter));
        self.oldest_on_board = waiting.first().map(|&i| board[i].tile);
        let keep = &mut self.scratch.keep;
        keep.clear();
        keep.extend(self.plan.iter().map(|e| e.tile));
        keep.extend(waiting.iter().map(|&i| board[i].tile));
        self.distances.retain(|t| keep.contains(&t));
        match self.route {
            TaskRoute::Negotiation => self.choose(board, &waiting),
            TaskRoute::Auction => self.choose_ssi(board, &waiting),
            TaskRoute::Claims => self.decide_claims(board, &waiting),
            TaskRoute::Planner => {}
        }
        self.scratch.waiting = waiting;
    }

    /// ChoosePartner's loop over the waiting announcements, in trying order.
    fn choose(&mut self, board: &[Announcement], waiting: &[usize]) {
        if !self.link.perfect() && self.still_talking() {
            return;
        }
        if self.plan.len() >= self.queue {
            return;
        }
        self.refusals
            .keep_if_same(self.tile, self.odometer, self.since_gather, &self.plan);
        for a in waiting.iter().map(|&i| &board[i]) {
            if self.plan.iter().any(|e| e.task == a.task) || self.refusals.contains(a.task, a.tile)
            {
                continue;
            }
            let Some(candidate) = self.consider(a) else {
                self.refusals.add(a.task, a.tile);
                continue;
            };
            self.readiness = Some(Readiness {
                gatherer: self.id,
                hunter: a.hunter,
                task: a.task,
            });
            self.negotiation = Negotiation::AwaitingHunter {
                c: candidate,
                since: self.tick,
            };
            return;
        }
    }

    /// Steps 1-3 of ChoosePartner for one waiting hunter's task.
    fn consider(&mut self, a: &Announcement) -> Option<Candidate> {
        let entry = PlanEntry {
            task: a.task,
            tile: a.tile,
            share: 0.0,
            agreed_odometer: self.odometer,
        };
        let mut all = std::mem::take(&mut self.scratch.all);
        all.clear();
        all.extend_from_slice(&self.plan);
        all.push(entry);
        self.route(&all);
        let candidate = self.judge(a, &all);
        self.scratch.all = all;
        candidate
    }

    /// Steps 2-3 for the plan `all` (the candidate last), routed by [`Gatherer::route`].
    fn judge(&self, a: &Announcement, all: &[PlanEntry]) -> Option<Candidate> {
        let (route, costs) = (&self.scratch.route, &self.scratch.costs);
        // Step 2: the candidate itself must not be in state 3 under its temporary cost.
        let cand_pos = route.order.iter().position(|&i| i == all.len() - 1)?;
        let cand_cost = costs[cand_pos];
        if self.reasoner.state(cand_cost) == MarginState::Unprofitable {
            return None;
        }
        let interval = self.reasoner.interval(cand_cost)?;
        // Step 3: every task already in the plan must stay profitable with its agreed share.
        for (k, &i) in route.order.iter().enumerate() {
            if i != all.len() - 1 && !self.reasoner.profitable(all[i].share, costs[k]) {
                return None;
            }
        }
        let plan = route.order.iter().map(|&i| all[i]).collect();
        Some(Candidate {
            hunter: a.hunter,
            task: a.task,
            tile: a.tile,
            tick: self.tick,
            interval,
            plan,
            marginal: 0.0,
        })
    }

    /// Gamma over `entries` from the current tile (into `scratch.route`), and each entry's
    /// temporary cost c' in path order (`scratch.costs`): the cost that would be booked if the
    /// path were followed.
    fn route(&mut self, entries: &[PlanEntry]) {
        let n = entries.len();
        let grid = &*self.grid;
        let Scratch {
            from_start,
            between,
            orderer,
            route,
            costs,
            ..
        } = &mut self.scratch;
        from_start.clear();
        from_start.extend(
            entries
                .iter()
                .map(|e| self.distances.between(grid, self.tile, e.tile)),
        );
        between.clear();
        between.resize(n * n, 0.0);
        for i in 0..n {
            for j in (i + 1)..n {
                let d = self
                    .distances
                    .between(grid, entries[i].tile, entries[j].tile);
                between[i * n + j] = d;
                between[j * n + i] = d;
            }
        }
        match self.ordering {
            PlanOrdering::Optimal => orderer.optimal(from_start, between, route),
            PlanOrdering::Greedy => orderer.greedy(from_start, between, route),
        }
        costs.clear();
        let mut along = 0.0;
        for (k, &i) in route.order.iter().enumerate() {
            along += route.legs[k];
            costs.push(match self.cost_model {
                // The distance already moved since the last gather belongs to the next task.
                CostModel::Leg => route.legs[k] + if k == 0 { self.since_gather } else { 0.0 },
                CostModel::Cumulative => (self.odometer - entries[i].agreed_odometer) + along,
            });
        }
    }

    /// Phase 5: up to `speed` steps along Gamma (or the idle behaviour).
    #[must_use]
    pub fn poll_step(&mut self) -> Step {
        let mut step = Step::default();
        self.poll_step_into(&mut step);
        step
    }

    /// [`Gatherer::poll_step`] into `step` (overwritten; its buffer reused).
    pub fn poll_step_into(&mut self, step: &mut Step) {
        let tiles = &mut step.tiles;
        tiles.clear();
        let mut cur = self.tile;
        let mut next = 0;
        for _ in 0..self.speed {
            while next < self.plan.len() && self.plan[next].tile == cur {
                next += 1;
            }
            let goal = match self.plan.get(next) {
                Some(e) => e.tile,
                None if self.plan.is_empty() && self.idle == IdleBehaviour::TowardBoard => {
                    match self.oldest_on_board {
                        Some(t) => t,
                        None => break,
                    }
                }
                None => break,
            };
            let Some(to) = self.distances.step_toward(&self.grid, cur, goal) else {
                break;
            };
            tiles.push(to);
            cur = to;
        }
        step.claim = self.claim;
        step.tally = self.link.step_tally();
    }
}

mod allocate;
mod refusals;
mod talk;
