//! The second stage: raw fields to the validated `Params`, with the paper's defaults
//! (`Params::paper()`) for keys left out, and to the runtime's settings (`Runtime::default()` for
//! keys left out). Every range and every rule between keys is checked here; after this the model
//! and the runtime trust the values.

use std::path::Path;

use hgmp_model::limits;
use hgmp_model::params::{
    AuctionPrice, CostModel, Frontier, IdleBehaviour, Margins, OfferOrder, Params, PlanOrdering,
    Scheme, StartPlacement,
};

use crate::error::{ConfigError, Origins};
use crate::fields::Fields;
use crate::grid::{self, GridSpec};
use crate::raw::{RawAgents, RawConfig, RawGatherer, RawHunter, RawRuntime};
use crate::{Mission, Runtime};

pub(crate) const SCHEMES: &[(&str, Scheme)] = &[
    ("hunter-gatherer", Scheme::HunterGatherer),
    ("single-type", Scheme::SingleType),
];
pub(crate) const STARTS: &[(&str, StartPlacement)] = &[
    ("border", StartPlacement::Border),
    ("random", StartPlacement::Random),
];
pub(crate) const FRONTIERS: &[(&str, Frontier)] = &[
    ("nearest", Frontier::Nearest),
    ("coordinated", Frontier::Coordinated),
];
pub(crate) const ORDERINGS: &[(&str, PlanOrdering)] = &[
    ("optimal", PlanOrdering::Optimal),
    ("greedy", PlanOrdering::Greedy),
];
pub(crate) const COST_MODELS: &[(&str, CostModel)] = &[
    ("leg", CostModel::Leg),
    ("cumulative", CostModel::Cumulative),
];
pub(crate) const IDLES: &[(&str, IdleBehaviour)] = &[
    ("stay", IdleBehaviour::Stay),
    ("toward_board", IdleBehaviour::TowardBoard),
];
pub(crate) const PRICES: &[(&str, AuctionPrice)] = &[
    ("second", AuctionPrice::Second),
    ("first", AuctionPrice::First),
];
pub(crate) const OFFER_ORDERS: &[(&str, OfferOrder)] = &[
    ("random", OfferOrder::Random),
    ("generous_first", OfferOrder::GenerousFirst),
];

const MAX_SPEED: u32 = limits::SPEED.1;

pub(crate) fn validate(
    raw: RawConfig,
    origins: &Origins,
    base_dir: &Path,
) -> Result<Mission, ConfigError> {
    let f = Fields { origins };
    let params = params(&raw, &f, base_dir)?;
    let runtime = runtime(&raw.runtime, &f)?;
    Ok(Mission {
        params,
        runtime,
        faults: Vec::new(),
        restart: Default::default(),
        expect: Vec::new(),
    })
}

/// The `[runtime]` section: bounds on how long processes wait for each other.
fn runtime(raw: &RawRuntime, f: &Fields<'_>) -> Result<Runtime, ConfigError> {
    const MAX_MS: u64 = 3_600_000;
    let d = Runtime::default();
    Ok(Runtime {
        phase_deadline_ms: f.uint64(
            "runtime.phase_deadline_ms",
            raw.phase_deadline_ms,
            d.phase_deadline_ms,
            1..=MAX_MS,
        )?,
        join_timeout_ms: f.uint64(
            "runtime.join_timeout_ms",
            raw.join_timeout_ms,
            d.join_timeout_ms,
            1..=MAX_MS,
        )?,
        world_timeout_ms: f.uint64(
            "runtime.world_timeout_ms",
            raw.world_timeout_ms,
            d.world_timeout_ms,
            1..=MAX_MS,
        )?,
        spin_us: f.uint64("runtime.spin_us", raw.spin_us, d.spin_us, 0..=1_000_000)?,
        fuse_phases: raw.fuse_phases.unwrap_or(d.fuse_phases),
    })
}

fn params(raw: &RawConfig, f: &Fields<'_>, base_dir: &Path) -> Result<Params, ConfigError> {
    let d = Params::paper();

    let scheme = f.choice("scheme", raw.scheme.as_deref(), d.scheme, SCHEMES)?;
    let grid = grid::resolve(&raw.grid, f, base_dir)?;
    let team = team(&raw.agents, scheme, f, &d)?;
    let tasks = tasks(raw.tasks.count, &grid, f, d.tasks)?;
    let hunter = hunter(&raw.hunter, f, &d)?;
    let gatherer = gatherer(&raw.gatherer, f, &d)?;

    let rho_hunter = f.number(
        "cost.rho_hunter",
        raw.cost.rho_hunter,
        d.rho_hunter,
        non_negative,
        ">= 0",
    )?;
    let rho_gatherer = f.number(
        "cost.rho_gatherer",
        raw.cost.rho_gatherer,
        d.rho_gatherer,
        non_negative,
        ">= 0",
    )?;
    if rho_hunter == 0.0 && rho_gatherer == 0.0 {
        return Err(f.conflict(
            &["cost.rho_hunter", "cost.rho_gatherer"],
            "`cost.rho_hunter` and `cost.rho_gatherer` are both 0; at least one must be above 0"
                .to_owned(),
        ));
    }

    Ok(Params {
        scheme,
        grid_width: grid.width,
        grid_height: grid.height,
        connectivity: grid.connectivity,
        obstacles: grid.obstacles,
        hunters: team.hunters,
        gatherers: team.gatherers,
        generalists: team.generalists,
        start: team.start,
        speed_hunter: team.speed_hunter,
        speed_gatherer: team.speed_gatherer,
        speed_generalist: team.speed_generalist,
        tasks,
        iterations: f.uint(
            "mission.iterations",
            raw.mission.iterations,
            d.iterations,
            1..=limits::TICKS.1,
            "",
        )?,
        seed: f.seed("mission.seed", raw.mission.seed, d.seed)?,
        perpetual: raw.mission.perpetual.unwrap_or(d.perpetual),
        reward_hunt: f.number(
            "reward.hunt",
            raw.reward.hunt,
            d.reward_hunt,
            non_negative,
            ">= 0",
        )?,
        reward_gather: f.number(
            "reward.gather",
            raw.reward.gather,
            d.reward_gather,
            non_negative,
            ">= 0",
        )?,
        reward_extra: f.number(
            "reward.extra",
            raw.reward.extra,
            d.reward_extra,
            non_negative,
            ">= 0",
        )?,
        hunter_margins: hunter.margins,
        hunter_sensing_radius: hunter.sensing_radius,
        hunter_patience: hunter.patience,
        hunter_frontier: hunter.frontier,
        gatherer_margins: gatherer.margins,
        gatherer_queue: gatherer.queue,
        gatherer_sensing_radius: gatherer.sensing_radius,
        gatherer_ordering: gatherer.ordering,
        gatherer_cost_model: gatherer.cost_model,
        gatherer_idle: gatherer.idle,
        rho_hunter,
        rho_gatherer,
        forget_after: f.uint(
            "map.forget_after",
            raw.map.forget_after,
            d.forget_after,
            1..=limits::TICKS.1,
            "",
        )?,
        auction_price: f.choice(
            "auction.price",
            raw.auction.price.as_deref(),
            d.auction_price,
            PRICES,
        )?,
        bargain_order: f.choice(
            "bargain.order",
            raw.bargain.order.as_deref(),
            d.bargain_order,
            OFFER_ORDERS,
        )?,
        recovery_window: f.uint(
            "mission.recovery_window",
            raw.mission.recovery_window,
            d.recovery_window,
            0..=limits::TICKS.1,
            "",
        )?,
        comms: crate::comms::comms(&raw.comms, f)?,
    })
}

fn non_negative(x: f64) -> bool {
    x >= 0.0
}

fn margin(x: f64) -> bool {
    (limits::MARGIN.0..=limits::MARGIN.1).contains(&x)
}

struct Team {
    hunters: u32,
    gatherers: u32,
    generalists: u32,
    start: StartPlacement,
    speed_hunter: u32,
    speed_gatherer: u32,
    speed_generalist: u32,
}

fn team(raw: &RawAgents, scheme: Scheme, f: &Fields<'_>, d: &Params) -> Result<Team, ConfigError> {
    // The single-type baseline runs generalists only, so its hunter and gatherer counts may be 0.
    let (lo, note) = match scheme {
        Scheme::HunterGatherer => (1, r#" with scheme = "hunter-gatherer""#),
        Scheme::SingleType => (0, r#" with scheme = "single-type""#),
    };
    let rule = &["scheme"];
    let hunters = f.uint_ruled(
        "agents.hunters",
        raw.hunters,
        d.hunters,
        lo..=limits::TEAM.1,
        note,
        rule,
    )?;
    let gatherers = f.uint_ruled(
        "agents.gatherers",
        raw.gatherers,
        d.gatherers,
        lo..=limits::TEAM.1,
        note,
        rule,
    )?;
    let speed = |key, value| f.uint(key, value, 1, 1..=MAX_SPEED, "");
    Ok(Team {
        hunters,
        gatherers,
        generalists: f.uint_labelled(
            "agents.generalists",
            raw.generalists,
            hunters + gatherers,
            "default: hunters + gatherers",
            limits::GENERALISTS.0..=limits::GENERALISTS.1,
            "",
        )?,
        start: f.choice("agents.start", raw.start.as_deref(), d.start, STARTS)?,
        speed_hunter: speed("agents.speed.hunter", raw.speed.hunter)?,
        speed_gatherer: speed("agents.speed.gatherer", raw.speed.gatherer)?,
        speed_generalist: speed("agents.speed.generalist", raw.speed.generalist)?,
    })
}

/// The keys that bound the number of tasks.
const GRID_KEYS: &[&str] = &["grid.map", "grid.width", "grid.height", "grid.obstacles"];

fn tasks(
    count: Option<i64>,
    grid: &GridSpec,
    f: &Fields<'_>,
    default: u32,
) -> Result<u32, ConfigError> {
    const MAX_TASKS: u32 = 100_000;
    let max = u32::try_from(grid.max_tasks.min(u64::from(MAX_TASKS))).unwrap_or(MAX_TASKS);
    if max == 0 {
        let shown = count.map_or_else(|| format!("{default} (default)"), |c| c.to_string());
        let allowed = format!("none: the count must be {}", grid.max_tasks_reason);
        let mut keys = vec!["tasks.count"];
        keys.extend_from_slice(GRID_KEYS);
        return Err(ConfigError::OutOfRange {
            origin: f.origins.of_any(&keys),
            key: "tasks.count".to_owned(),
            value: shown,
            allowed,
        });
    }
    let note = if max < MAX_TASKS {
        format!(", {}", grid.max_tasks_reason)
    } else {
        String::new()
    };
    f.uint_ruled("tasks.count", count, default, 1..=max, &note, GRID_KEYS)
}

struct Role {
    margins: Margins,
    sensing_radius: f64,
    patience: u32,
    frontier: Frontier,
}

fn hunter(raw: &RawHunter, f: &Fields<'_>, d: &Params) -> Result<Role, ConfigError> {
    let m = d.hunter_margins;
    Ok(Role {
        margins: Margins {
            alpha: f.number("hunter.alpha", raw.alpha, m.alpha, margin, "0..=10")?,
            beta: f.number("hunter.beta", raw.beta, m.beta, margin, "0..=10")?,
        },
        // At least 1.5 so that a hunter always sees its 8 neighbours (distance sqrt 2).
        sensing_radius: f.number(
            "hunter.sensing_radius",
            raw.sensing_radius,
            d.hunter_sensing_radius,
            |r| (limits::HUNTER_RADIUS.0..=limits::HUNTER_RADIUS.1).contains(&r),
            "1.5..=50",
        )?,
        patience: f.uint(
            "hunter.patience",
            raw.patience,
            d.hunter_patience,
            1..=limits::PATIENCE.1,
            "",
        )?,
        frontier: f.choice(
            "hunter.frontier",
            raw.frontier.as_deref(),
            d.hunter_frontier,
            FRONTIERS,
        )?,
    })
}

struct Gatherer {
    margins: Margins,
    queue: u32,
    sensing_radius: f64,
    ordering: PlanOrdering,
    cost_model: CostModel,
    idle: IdleBehaviour,
}

fn gatherer(raw: &RawGatherer, f: &Fields<'_>, d: &Params) -> Result<Gatherer, ConfigError> {
    let m = d.gatherer_margins;
    let ordering = f.choice(
        "gatherer.ordering",
        raw.ordering.as_deref(),
        d.gatherer_ordering,
        ORDERINGS,
    )?;
    // Held-Karp is exponential in the queue; greedy ordering allows longer plans.
    let (max_queue, note) = match ordering {
        PlanOrdering::Optimal => (
            limits::QUEUE_OPTIMAL.1,
            r#" with gatherer.ordering = "optimal""#,
        ),
        PlanOrdering::Greedy => (
            limits::QUEUE_GREEDY.1,
            r#" with gatherer.ordering = "greedy""#,
        ),
    };
    Ok(Gatherer {
        margins: Margins {
            alpha: f.number("gatherer.alpha", raw.alpha, m.alpha, margin, "0..=10")?,
            beta: f.number("gatherer.beta", raw.beta, m.beta, margin, "0..=10")?,
        },
        queue: f.uint_ruled(
            "gatherer.queue",
            raw.queue,
            d.gatherer_queue,
            1..=max_queue,
            note,
            &["gatherer.ordering"],
        )?,
        sensing_radius: f.number(
            "gatherer.sensing_radius",
            raw.sensing_radius,
            d.gatherer_sensing_radius,
            |r| r > 0.0 && r <= limits::GATHERER_RADIUS_MAX,
            "0 < r <= 50",
        )?,
        ordering,
        cost_model: f.choice(
            "gatherer.cost_model",
            raw.cost_model.as_deref(),
            d.gatherer_cost_model,
            COST_MODELS,
        )?,
        idle: f.choice("gatherer.idle", raw.idle.as_deref(), d.gatherer_idle, IDLES)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::allowed_words;
    use crate::keys::find;

    /// The words accepted here are the words documented in `keys()`.
    #[test]
    fn choices_match_the_key_docs() {
        let cases = [
            ("scheme", allowed_words(SCHEMES)),
            ("agents.start", allowed_words(STARTS)),
            ("hunter.frontier", allowed_words(FRONTIERS)),
            ("gatherer.ordering", allowed_words(ORDERINGS)),
            ("gatherer.cost_model", allowed_words(COST_MODELS)),
            ("gatherer.idle", allowed_words(IDLES)),
            ("auction.price", allowed_words(PRICES)),
            ("bargain.order", allowed_words(OFFER_ORDERS)),
            ("comms.board", allowed_words(crate::comms::BOARDS)),
        ];
        for (key, words) in cases {
            assert_eq!(find(key).map(|k| k.allowed), Some(words.as_str()), "{key}");
        }
    }
}
