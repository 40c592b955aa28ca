//! The header's configuration to and from the model's `Params`. Reading checks every value
//! against the ranges `hgmp-config` allows, so that a corrupted header is an error here and
//! never a panic (or a huge allocation) in the model.

use crate::error::RecordError;
use crate::format::{AgentRef, CommsRec, ObstaclesRec, ParamsRec, RoleRec};
use hgmp_model::comms::{BoardScope, Comms};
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
            comms: CommsRec {
                latency_to_hunter: p.comms.latency_to_hunter,
                latency_to_gatherer: p.comms.latency_to_gatherer,
                loss: p.comms.loss,
                range: p.comms.range,
                board: match p.comms.board {
                    BoardScope::Global => 0,
                    BoardScope::InRange => 1,
                },
                timeout: p.comms.timeout,
            },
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

impl ParamsRec {
    /// The model's parameters: the choices decoded here, every range judged by
    /// [`Params::check`] (the limits the config reader applies: a recording cannot hold what a
    /// config could not say). Only the grid's size is checked first, before the map's tiles
    /// are unpacked.
    pub fn to_params(&self) -> Result<Params, RecordError> {
        let limit = |e: limits::LimitError| RecordError::BadParams(e.to_string());
        let side = |key, v: u32| {
            let (lo, hi) = limits::GRID_SIDE;
            if (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(bad(key, v, &format!("{lo}..={hi}")))
            }
        };
        let w = side("grid.width", self.grid_width)?;
        let h = side("grid.height", self.grid_height)?;
        let n = w as usize * h as usize;
        let obstacles = match &self.obstacles {
            ObstaclesRec::None => Obstacles::None,
            ObstaclesRec::Random { density } => Obstacles::Random { density: *density },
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
            hunters: self.hunters,
            gatherers: self.gatherers,
            generalists: self.generalists,
            start: choice(
                "agents.start",
                self.start,
                &[StartPlacement::Border, StartPlacement::Random],
            )?,
            speed_hunter: self.speed_hunter,
            speed_gatherer: self.speed_gatherer,
            speed_generalist: self.speed_generalist,
            tasks: self.tasks,
            iterations: self.iterations,
            seed: self.seed,
            perpetual: self.perpetual,
            reward_hunt: self.reward_hunt,
            reward_gather: self.reward_gather,
            reward_extra: self.reward_extra,
            hunter_margins: Margins {
                alpha: self.hunter_alpha,
                beta: self.hunter_beta,
            },
            hunter_sensing_radius: self.hunter_sensing_radius,
            hunter_patience: self.hunter_patience,
            hunter_frontier: choice(
                "hunter.frontier",
                self.hunter_frontier,
                &[Frontier::Nearest, Frontier::Coordinated],
            )?,
            gatherer_margins: Margins {
                alpha: self.gatherer_alpha,
                beta: self.gatherer_beta,
            },
            gatherer_queue: self.gatherer_queue,
            gatherer_sensing_radius: self.gatherer_sensing_radius,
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
            rho_hunter: self.rho_hunter,
            rho_gatherer: self.rho_gatherer,
            forget_after: self.forget_after,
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
            recovery_window: self.recovery_window,
            comms: Comms {
                latency_to_hunter: self.comms.latency_to_hunter,
                latency_to_gatherer: self.comms.latency_to_gatherer,
                loss: self.comms.loss,
                range: self.comms.range,
                board: choice(
                    "comms.board",
                    self.comms.board,
                    &[BoardScope::Global, BoardScope::InRange],
                )?,
                timeout: self.comms.timeout,
            },
        };
        p.check().map_err(limit)?;
        if p.agent_count() == 0 {
            return Err(RecordError::BadParams("the mission has no agent".into()));
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(edit: impl Fn(&mut ParamsRec)) -> String {
        let mut rec = ParamsRec::from(&Params::paper());
        edit(&mut rec);
        rec.to_params().unwrap_err().to_string()
    }

    #[test]
    fn a_header_is_held_to_the_config_readers_limits() {
        assert_eq!(
            ParamsRec::from(&Params::paper()).to_params().unwrap(),
            Params::paper()
        );
        // Each refused by the model's one statement of the limits, naming its key.
        type Edit = fn(&mut ParamsRec);
        let cases: [(&str, Edit); 5] = [
            ("gatherer.sensing_radius", |r| {
                r.gatherer_sensing_radius = 0.0
            }),
            ("grid.obstacles", |r| {
                r.obstacles = ObstaclesRec::Random { density: 0.9 }
            }),
            ("agents.hunters", |r| r.hunters = 5000),
            ("gatherer.queue", |r| r.gatherer_queue = 11),
            ("grid.width", |r| r.grid_width = 5000),
        ];
        for (key, edit) in cases {
            let e = refused(edit);
            assert!(e.contains(key), "{key}: {e}");
        }
    }
}
