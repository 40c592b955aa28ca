//! The header's configuration to and from the model's `Params`. Reading checks every value
//! against the ranges `hgmp-config` allows, so that a corrupted header is an error here and
//! never a panic (or a huge allocation) in the model.

use crate::error::RecordError;
use crate::format::{AgentRef, ObstaclesRec, ParamsRec, RoleRec};
use hgmp_model::limits;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::{
    AuctionPrice, Connectivity, CostModel, Frontier, IdleBehaviour, Margins, Obstacles, OfferOrder,
    Params, PlanOrdering, Scheme, StartPlacement,
};

impl From<&Params> for ParamsRec {
    fn from(p: &Params) -> Self {
        ParamsRec {
            scheme: match p.scheme {
                Scheme::HunterGatherer => 0,
                Scheme::SingleType => 1,
            },
            grid_width: p.grid_width,
            grid_height: p.grid_height,
            connectivity: match p.connectivity {
                Connectivity::Four => 4,
                Connectivity::Eight => 8,
            },
            obstacles: match &p.obstacles {
                Obstacles::None => ObstaclesRec::None,
                Obstacles::Random { density } => ObstaclesRec::Random { density: *density },
                Obstacles::Map { name, blocked } => ObstaclesRec::Map {
                    name: name.clone(),
                    blocked: pack_bits(blocked),
                },
            },
            hunters: p.hunters,
            gatherers: p.gatherers,
            generalists: p.generalists,
            start: match p.start {
                StartPlacement::Border => 0,
                StartPlacement::Random => 1,
            },
            speed_hunter: p.speed_hunter,
            speed_gatherer: p.speed_gatherer,
            speed_generalist: p.speed_generalist,
            tasks: p.tasks,
            iterations: p.iterations,
            seed: p.seed,
            perpetual: p.perpetual,
            reward_hunt: p.reward_hunt,
            reward_gather: p.reward_gather,
            reward_extra: p.reward_extra,
            hunter_alpha: p.hunter_margins.alpha,
            hunter_beta: p.hunter_margins.beta,
            hunter_sensing_radius: p.hunter_sensing_radius,
            hunter_patience: p.hunter_patience,
            hunter_frontier: match p.hunter_frontier {
                Frontier::Nearest => 0,
                Frontier::Coordinated => 1,
            },
            gatherer_alpha: p.gatherer_margins.alpha,
            gatherer_beta: p.gatherer_margins.beta,
            gatherer_queue: p.gatherer_queue,
            gatherer_sensing_radius: p.gatherer_sensing_radius,
            gatherer_ordering: match p.gatherer_ordering {
                PlanOrdering::Optimal => 0,
                PlanOrdering::Greedy => 1,
            },
            gatherer_cost_model: match p.gatherer_cost_model {
                CostModel::Leg => 0,
                CostModel::Cumulative => 1,
            },
            gatherer_idle: match p.gatherer_idle {
                IdleBehaviour::Stay => 0,
                IdleBehaviour::TowardBoard => 1,
            },
            rho_hunter: p.rho_hunter,
            rho_gatherer: p.rho_gatherer,
            forget_after: p.forget_after,
            auction_price: match p.auction_price {
                AuctionPrice::Second => 0,
                AuctionPrice::First => 1,
            },
            bargain_order: match p.bargain_order {
                OfferOrder::Random => 0,
                OfferOrder::GenerousFirst => 1,
            },
            recovery_window: p.recovery_window,
        }
    }
}

fn pack_bits(bits: &[bool]) -> Vec<u8> {
    let mut out = vec![0u8; bits.len().div_ceil(8)];
    for (i, _) in bits.iter().enumerate().filter(|(_, b)| **b) {
        out[i / 8] |= 1 << (i % 8);
    }
    out
}

fn unpack_bits(bytes: &[u8], n: usize) -> Vec<bool> {
    (0..n).map(|i| bytes[i / 8] & (1 << (i % 8)) != 0).collect()
}

fn bad(key: &str, value: impl std::fmt::Display, allowed: &str) -> RecordError {
    RecordError::BadParams(format!("{key} = {value}, allowed {allowed}"))
}

fn choice<T: Copy>(key: &str, v: u8, options: &[T]) -> Result<T, RecordError> {
    options
        .get(v as usize)
        .copied()
        .ok_or_else(|| bad(key, v, &format!("0..={}", options.len() - 1)))
}

fn uint(key: &str, v: u32, lo: u32, hi: u32) -> Result<u32, RecordError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(bad(key, v, &format!("{lo}..={hi}")))
    }
}

fn number(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, RecordError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(bad(key, v, &format!("{lo}..={hi}")))
    }
}

impl ParamsRec {
    /// The model's parameters, each value checked against the ranges of `hgmp-config`.
    pub fn to_params(&self) -> Result<Params, RecordError> {
        let w = uint("grid.width", self.grid_width, 1, 4096)?;
        let h = uint("grid.height", self.grid_height, 1, 4096)?;
        let n = w as usize * h as usize;
        let obstacles = match &self.obstacles {
            ObstaclesRec::None => Obstacles::None,
            ObstaclesRec::Random { density } => Obstacles::Random {
                density: number("grid.obstacles", *density, 0.0, 0.9)?,
            },
            ObstaclesRec::Map { name, blocked } => {
                if blocked.len() != n.div_ceil(8) {
                    return Err(bad(
                        "the map's blocked tiles",
                        format!("{} bytes", blocked.len()),
                        &format!("{} bytes for {w}x{h}", n.div_ceil(8)),
                    ));
                }
                Obstacles::Map {
                    name: name.clone(),
                    blocked: unpack_bits(blocked, n),
                }
            }
        };
        let margin = |key, v| number(key, v, limits::MARGIN.0, limits::MARGIN.1);
        let p = Params {
            scheme: choice(
                "scheme",
                self.scheme,
                &[Scheme::HunterGatherer, Scheme::SingleType],
            )?,
            grid_width: w,
            grid_height: h,
            connectivity: match self.connectivity {
                4 => Connectivity::Four,
                8 => Connectivity::Eight,
                v => return Err(bad("grid.connectivity", v, "4 or 8")),
            },
            obstacles,
            hunters: uint("agents.hunters", self.hunters, 0, limits::TEAM.1)?,
            gatherers: uint("agents.gatherers", self.gatherers, 0, limits::TEAM.1)?,
            generalists: uint(
                "agents.generalists",
                self.generalists,
                0,
                limits::GENERALISTS.1,
            )?,
            start: choice(
                "agents.start",
                self.start,
                &[StartPlacement::Border, StartPlacement::Random],
            )?,
            speed_hunter: uint("agents.speed.hunter", self.speed_hunter, 1, limits::SPEED.1)?,
            speed_gatherer: uint(
                "agents.speed.gatherer",
                self.speed_gatherer,
                1,
                limits::SPEED.1,
            )?,
            speed_generalist: uint(
                "agents.speed.generalist",
                self.speed_generalist,
                1,
                limits::SPEED.1,
            )?,
            tasks: uint("tasks.count", self.tasks, 1, (n as u32).max(1))?,
            iterations: uint("mission.iterations", self.iterations, 1, limits::TICKS.1)?,
            seed: self.seed,
            perpetual: self.perpetual,
            reward_hunt: number("reward.hunt", self.reward_hunt, 0.0, f64::MAX)?,
            reward_gather: number("reward.gather", self.reward_gather, 0.0, f64::MAX)?,
            reward_extra: number("reward.extra", self.reward_extra, 0.0, f64::MAX)?,
            hunter_margins: Margins {
                alpha: margin("hunter.alpha", self.hunter_alpha)?,
                beta: margin("hunter.beta", self.hunter_beta)?,
            },
            hunter_sensing_radius: number(
                "hunter.sensing_radius",
                self.hunter_sensing_radius,
                limits::HUNTER_RADIUS.0,
                limits::HUNTER_RADIUS.1,
            )?,
            hunter_patience: uint(
                "hunter.patience",
                self.hunter_patience,
                1,
                limits::PATIENCE.1,
            )?,
            hunter_frontier: choice(
                "hunter.frontier",
                self.hunter_frontier,
                &[Frontier::Nearest, Frontier::Coordinated],
            )?,
            gatherer_margins: Margins {
                alpha: margin("gatherer.alpha", self.gatherer_alpha)?,
                beta: margin("gatherer.beta", self.gatherer_beta)?,
            },
            gatherer_queue: uint(
                "gatherer.queue",
                self.gatherer_queue,
                1,
                limits::QUEUE_GREEDY.1,
            )?,
            gatherer_sensing_radius: number(
                "gatherer.sensing_radius",
                self.gatherer_sensing_radius,
                0.0,
                limits::GATHERER_RADIUS_MAX,
            )?,
            gatherer_ordering: choice(
                "gatherer.ordering",
                self.gatherer_ordering,
                &[PlanOrdering::Optimal, PlanOrdering::Greedy],
            )?,
            gatherer_cost_model: choice(
                "gatherer.cost_model",
                self.gatherer_cost_model,
                &[CostModel::Leg, CostModel::Cumulative],
            )?,
            gatherer_idle: choice(
                "gatherer.idle",
                self.gatherer_idle,
                &[IdleBehaviour::Stay, IdleBehaviour::TowardBoard],
            )?,
            rho_hunter: number("cost.rho_hunter", self.rho_hunter, 0.0, f64::MAX)?,
            rho_gatherer: number("cost.rho_gatherer", self.rho_gatherer, 0.0, f64::MAX)?,
            forget_after: uint("map.forget_after", self.forget_after, 1, limits::TICKS.1)?,
            auction_price: choice(
                "auction.price",
                self.auction_price,
                &[AuctionPrice::Second, AuctionPrice::First],
            )?,
            bargain_order: choice(
                "bargain.order",
                self.bargain_order,
                &[OfferOrder::Random, OfferOrder::GenerousFirst],
            )?,
            recovery_window: uint(
                "mission.recovery_window",
                self.recovery_window,
                0,
                limits::TICKS.1,
            )?,
        };
        if p.agent_count() == 0 {
            return Err(RecordError::BadParams("the mission has no agent".into()));
        }
        // Every limit, as the config reader applies it (a recording cannot hold what a config
        // could not say).
        p.check()
            .map_err(|e| RecordError::BadParams(e.to_string()))?;
        Ok(p)
    }
}

impl From<AgentId> for AgentRef {
    fn from(a: AgentId) -> Self {
        AgentRef {
            role: match a.role {
                Role::Hunter => RoleRec::Hunter,
                Role::Gatherer => RoleRec::Gatherer,
                Role::Generalist => RoleRec::Generalist,
            },
            index: a.index,
        }
    }
}

impl From<AgentRef> for AgentId {
    fn from(a: AgentRef) -> Self {
        AgentId {
            role: match a.role {
                RoleRec::Hunter => Role::Hunter,
                RoleRec::Gatherer => Role::Gatherer,
                RoleRec::Generalist => Role::Generalist,
            },
            index: a.index,
        }
    }
}

impl RoleRec {
    pub fn name(self) -> &'static str {
        match self {
            RoleRec::Hunter => "hunter",
            RoleRec::Gatherer => "gatherer",
            RoleRec::Generalist => "generalist",
        }
    }
}

impl std::fmt::Display for AgentRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.role.name(), self.index)
    }
}
