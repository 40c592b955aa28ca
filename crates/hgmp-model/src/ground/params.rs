//! The validated parameters of one mission (SPEC.md section 1). Built by `hgmp-config` from TOML;
//! the model trusts these values (ranges are checked there), so nothing here parses or fails.

pub use crate::ground::grid::Connectivity;

use crate::ground::comms::Comms;
use crate::ground::ids::{AgentId, Role};
use serde::Serialize;

/// Which scheme a mission runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Hunters detect, gatherers complete; tasks are traded on the board.
    HunterGatherer,
    /// The baseline of SPEC section 10: generalists that detect and complete tasks themselves.
    SingleType,
}

impl Scheme {
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::HunterGatherer => "hunter-gatherer",
            Scheme::SingleType => "single-type",
        }
    }
}

/// What a detected task goes through between a hunter's detection and a gatherer's plan: the
/// seam of the model where missions differ (`docs/allocators.md`). The world, sensing,
/// exploration, the gatherers' motion and planning, the metrics and the books are the same for
/// every one.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(into = "String")]
pub enum Allocator {
    /// The paper's scheme: a bargain or a second-price auction with margins (SPEC sections 4-6).
    HunterGatherer,
    /// Every gatherer with room claims the announced task nearest to the end of its plan.
    Greedy,
    /// Sequential single-item auctions: the oldest announced task to every gatherer with room,
    /// the lowest marginal path cost wins.
    Ssi,
    /// The consensus-based bundle algorithm (Choi, Brunet and How 2009) among the gatherers.
    Cbba,
    /// An omniscient planner: idle gatherers assigned every tick by optimal assignment.
    Central,
    /// A user's allocator, registered by this name by the executable that runs the mission: a
    /// gatherer-side `GathererAllocator` that claims tasks, as `Greedy` and `Cbba` do.
    Own(String),
}

impl Allocator {
    /// The built-in allocators, in the order the documentation lists them.
    pub const BUILT_IN: [Allocator; 5] = [
        Allocator::HunterGatherer,
        Allocator::Greedy,
        Allocator::Ssi,
        Allocator::Cbba,
        Allocator::Central,
    ];

    /// The config spelling.
    pub fn name(&self) -> &str {
        match self {
            Allocator::HunterGatherer => "hunter-gatherer",
            Allocator::Greedy => "greedy",
            Allocator::Ssi => "ssi",
            Allocator::Cbba => "cbba",
            Allocator::Central => "central",
            Allocator::Own(name) => name,
        }
    }

    /// The allocator of this config spelling: a built-in one, or a user's.
    pub fn from_name(name: &str) -> Allocator {
        Allocator::BUILT_IN
            .into_iter()
            .find(|a| a.name() == name)
            .unwrap_or_else(|| Allocator::Own(name.to_owned()))
    }

    /// How a task gets from a hunter to a gatherer under this allocator.
    pub fn route(&self) -> TaskRoute {
        match self {
            Allocator::HunterGatherer => TaskRoute::Negotiation,
            Allocator::Ssi => TaskRoute::Auction,
            Allocator::Central => TaskRoute::Planner,
            Allocator::Greedy | Allocator::Cbba | Allocator::Own(_) => TaskRoute::Claims,
        }
    }

    /// Whether this is the paper's scheme (the default: hunters' margins and drops apply).
    pub fn is_scheme(&self) -> bool {
        *self == Allocator::HunterGatherer
    }
}

impl From<Allocator> for String {
    fn from(a: Allocator) -> String {
        a.name().to_owned()
    }
}

/// The path a task takes from its hunter to a gatherer: what the world books and what the
/// transports carry for an allocator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskRoute {
    /// Readiness, then the hunter's bargain or auction; the world books the hunter's report.
    Negotiation,
    /// Readiness, then the hunter's sealed auction of marginal costs (lowest wins); the world
    /// books the hunter's report.
    Auction,
    /// A gatherer-side allocator claims announced tasks in its step; the world books the first
    /// valid claim of each task and tells both parties in their next observation.
    Claims,
    /// The world itself assigns hidden tasks to idle gatherers; hunters do nothing.
    Planner,
}

/// How a hunter picks its frontier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Frontier {
    /// The nearest frontier by path distance (ties: lowest tile index).
    Nearest,
    /// As nearest, but skipping frontiers within the sensing radius of a lower-id hunter's target.
    Coordinated,
}

/// Order in which a hunter sends its three bargaining offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OfferOrder {
    /// Shuffled with the hunter's own random stream (the paper's Algorithm 1).
    Random,
    /// Most generous to the gatherer first (the authors' code).
    GenerousFirst,
}

/// What the winner of an auction pays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AuctionPrice {
    /// The second-highest bid (the paper, eqs. 9-11).
    Second,
    /// The winner's own bid (the authors' code).
    First,
}

/// How a gatherer orders the tasks of its plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanOrdering {
    /// The order with the shortest open path (exact, Held-Karp).
    Optimal,
    /// Nearest next task first (the authors' code).
    Greedy,
}

/// Which distance a gatherer counts as the cost of a task in its plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CostModel {
    /// The leg of the path that ends at the task: the costs sum to the distance moved.
    Leg,
    /// The whole distance from the gatherer to the task along the path.
    Cumulative,
}

/// What a gatherer with an empty plan does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IdleBehaviour {
    /// Stay where it is.
    Stay,
    /// Step toward the oldest task on the board.
    TowardBoard,
}

/// Where agents start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPlacement {
    /// Random free tiles on the map's border (the authors' code).
    Border,
    /// Random free tiles anywhere.
    Random,
}

/// Blocked tiles of the mission's grid, before the world is built.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Obstacles {
    /// Every tile is free.
    None,
    /// Each tile blocked with this probability, drawn from the mission's map stream.
    Random { density: f64 },
    /// Blocked tiles from a map file, row-major, `true` = blocked.
    Map {
        name: String,
        #[serde(skip_serializing)]
        blocked: Vec<bool>,
    },
}

/// Parameters of one role's reasoning (SPEC section 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Margins {
    pub alpha: f64,
    pub beta: f64,
}

/// Everything that defines a mission, together with the seed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Params {
    pub scheme: Scheme,
    /// What a detected task goes through on its way to a gatherer (hunter-gatherer scheme only).
    #[serde(skip_serializing_if = "Allocator::is_scheme")]
    pub allocator: Allocator,
    pub grid_width: u32,
    pub grid_height: u32,
    pub connectivity: Connectivity,
    pub obstacles: Obstacles,
    pub hunters: u32,
    pub gatherers: u32,
    /// Team size of the single-type baseline.
    pub generalists: u32,
    pub start: StartPlacement,
    pub speed_hunter: u32,
    pub speed_gatherer: u32,
    pub speed_generalist: u32,
    pub tasks: u32,
    pub iterations: u32,
    pub seed: u64,
    pub perpetual: bool,
    pub reward_hunt: f64,
    pub reward_gather: f64,
    pub reward_extra: f64,
    pub hunter_margins: Margins,
    pub hunter_sensing_radius: f64,
    pub hunter_patience: u32,
    pub hunter_frontier: Frontier,
    pub gatherer_margins: Margins,
    pub gatherer_queue: u32,
    pub gatherer_sensing_radius: f64,
    pub gatherer_ordering: PlanOrdering,
    pub gatherer_cost_model: CostModel,
    pub gatherer_idle: IdleBehaviour,
    pub rho_hunter: f64,
    pub rho_gatherer: f64,
    /// Ticks after which an explored tile is unknown again (perpetual mode only).
    pub forget_after: u32,
    pub auction_price: AuctionPrice,
    pub bargain_order: OfferOrder,
    /// Ticks a lost gatherer's assigned tasks wait for it to rejoin before they go back to
    /// `hidden` (SPEC section 8; 0: at once).
    pub recovery_window: u32,
    /// How negotiation messages travel (SPEC section 12); perfect by default.
    #[serde(skip_serializing_if = "Comms::is_perfect")]
    pub comms: Comms,
}

impl Params {
    /// The paper's default mission (section 5 of the paper, SPEC section 1).
    pub fn paper() -> Self {
        Params {
            scheme: Scheme::HunterGatherer,
            allocator: Allocator::HunterGatherer,
            grid_width: 100,
            grid_height: 100,
            connectivity: Connectivity::Four,
            obstacles: Obstacles::None,
            hunters: 4,
            gatherers: 2,
            generalists: 6,
            start: StartPlacement::Border,
            speed_hunter: 1,
            speed_gatherer: 1,
            speed_generalist: 1,
            tasks: 50,
            iterations: 1000,
            seed: 0,
            perpetual: true,
            reward_hunt: 140.0,
            reward_gather: 140.0,
            reward_extra: 140.0,
            hunter_margins: Margins {
                alpha: 0.35,
                beta: 0.35,
            },
            hunter_sensing_radius: 3.0,
            hunter_patience: 50,
            hunter_frontier: Frontier::Nearest,
            gatherer_margins: Margins {
                alpha: 0.15,
                beta: 0.15,
            },
            gatherer_queue: 4,
            gatherer_sensing_radius: 1.0,
            gatherer_ordering: PlanOrdering::Optimal,
            gatherer_cost_model: CostModel::Leg,
            gatherer_idle: IdleBehaviour::Stay,
            rho_hunter: 0.2,
            rho_gatherer: 1.0,
            forget_after: 500,
            auction_price: AuctionPrice::Second,
            bargain_order: OfferOrder::Random,
            recovery_window: 20,
            comms: Comms::perfect(),
        }
    }

    /// Every agent of the mission in sender order (hunters, then gatherers; or generalists):
    /// the order messages are handled in, and each agent's slot (its index here) on the wire.
    pub fn agents(&self) -> Vec<AgentId> {
        match self.scheme {
            Scheme::HunterGatherer => (0..self.hunters)
                .map(AgentId::hunter)
                .chain((0..self.gatherers).map(AgentId::gatherer))
                .collect(),
            Scheme::SingleType => (0..self.generalists).map(AgentId::generalist).collect(),
        }
    }

    /// The slot of `id` in [`Params::agents`], if it is an agent of the mission.
    pub fn slot_of(&self, id: AgentId) -> Option<u32> {
        match (self.scheme, id.role) {
            (Scheme::HunterGatherer, Role::Hunter) if id.index < self.hunters => Some(id.index),
            (Scheme::HunterGatherer, Role::Gatherer) if id.index < self.gatherers => {
                Some(self.hunters + id.index)
            }
            (Scheme::SingleType, Role::Generalist) if id.index < self.generalists => Some(id.index),
            _ => None,
        }
    }

    /// How a task reaches a gatherer: the allocator's route (single-type missions have none,
    /// and answer `Negotiation`, which they never use).
    pub fn route(&self) -> TaskRoute {
        self.allocator.route()
    }

    /// Number of agent processes / state machines in the mission.
    pub fn agent_count(&self) -> u32 {
        match self.scheme {
            Scheme::HunterGatherer => self.hunters + self.gatherers,
            Scheme::SingleType => self.generalists,
        }
    }
}
