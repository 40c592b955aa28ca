//! Every configuration key, declared once: its name, its codec (type, range or words, and with
//! them the check, the messages and the recorded form), its field in `Params` or `Runtime` with
//! its place in the recording, who reads it, and its documentation. The reader, the schema
//! check, `config/README.md`'s key table and the recording's parameters all follow from this
//! list, in its order (that of `config/paper.toml`); config/README.md says how to add a key.

use hgmp_model::comms::BoardScope;
use hgmp_model::limits;
use hgmp_model::params::{
    AuctionPrice, Connectivity, CostModel, Frontier, IdleBehaviour, OfferOrder, PlanOrdering,
    Scheme, StartPlacement,
};

use crate::codec::{
    AllocatorName, Blocked, Flag, Int, Int64, MaybeReal, Numbers, Real, Seed, Test, Words,
};
use crate::entry::{Entry, Key, alone, doc, model, runtime};

/// The most tasks a mission may have (also fewer than its free tiles).
pub(crate) const MAX_TASKS: u32 = 100_000;
/// The longest wait of the multi-process runtime, in ms.
const MAX_MS: u64 = 3_600_000;
const TEAM_IN_SINGLE_TYPE: &str = r#" (0..=1024 with scheme = "single-type")"#;

/// Every key, in the order of `config/paper.toml`.
pub(crate) static KEYS: &[&dyn Entry] = &[
    &Key {
        name: "scheme",
        codec: Words(&[
            ("hunter-gatherer", Scheme::HunterGatherer),
            ("single-type", Scheme::SingleType),
        ]),
        place: model!(scheme, at 0),
        read: alone(),
        doc: doc(
            "hunters and gatherers trading tasks, or the baseline of generalists that do both",
        ),
    },
    &Key {
        name: "allocator",
        codec: AllocatorName,
        place: model!(allocator, at 43 since 3),
        read: alone(),
        doc: doc(
            "what a detected task goes through to a gatherer (scheme = \"hunter-gatherer\"): \
             the paper's bargain and auction, or a baseline (docs/allocators.md)",
        ),
    },
    &Key {
        name: "grid.width",
        codec: Int(limits::GRID_SIDE.0, limits::GRID_SIDE.1),
        place: model!(grid_width, at 1),
        read: None,
        doc: doc("tiles along x (taken from the map when grid.map is set)"),
    },
    &Key {
        name: "grid.height",
        codec: Int(limits::GRID_SIDE.0, limits::GRID_SIDE.1),
        place: model!(grid_height, at 2),
        read: None,
        doc: doc("tiles along y (taken from the map when grid.map is set)"),
    },
    &Key {
        name: "grid.map",
        codec: Blocked::Map,
        // Recorded with `grid.obstacles`: the map's tiles are the obstacles.
        place: model!(obstacles),
        read: None,
        doc: doc("blocked tiles from a map file; width and height come from the map"),
    },
    &Key {
        name: "grid.connectivity",
        codec: Numbers(&[(4, Connectivity::Four), (8, Connectivity::Eight)]),
        place: model!(connectivity, at 3),
        read: alone(),
        doc: doc("4: unit steps; 8: also diagonals of cost sqrt 2, no corner cutting"),
    },
    &Key {
        name: "grid.obstacles",
        codec: Blocked::Density(Test::Below(limits::OBSTACLE_DENSITY_BELOW)),
        place: model!(obstacles, at 4),
        read: None,
        doc: doc("probability that a tile is blocked, drawn from the mission's seed")
            .note("; not with grid.map"),
    },
    &Key {
        name: "agents.hunters",
        codec: Int(limits::TEAM.0, limits::TEAM.1),
        place: model!(hunters, at 5),
        read: None,
        doc: doc("number of hunters (n_h)").note(TEAM_IN_SINGLE_TYPE),
    },
    &Key {
        name: "agents.gatherers",
        codec: Int(limits::TEAM.0, limits::TEAM.1),
        place: model!(gatherers, at 6),
        read: None,
        doc: doc("number of gatherers (n_g)").note(TEAM_IN_SINGLE_TYPE),
    },
    &Key {
        name: "agents.generalists",
        codec: Int(limits::GENERALISTS.0, limits::GENERALISTS.1),
        place: model!(generalists, at 7),
        read: None,
        doc: doc("team size of the single-type baseline").default_is("hunters + gatherers"),
    },
    &Key {
        name: "agents.start",
        codec: Words(&[
            ("border", StartPlacement::Border),
            ("random", StartPlacement::Random),
        ]),
        place: model!(start, at 8),
        read: alone(),
        doc: doc("agents start on random free tiles of the map's border, or anywhere"),
    },
    &Key {
        name: "agents.speed.hunter",
        codec: Int(limits::SPEED.0, limits::SPEED.1),
        place: model!(speed_hunter, at 9),
        read: alone(),
        doc: doc("steps a hunter moves per tick"),
    },
    &Key {
        name: "agents.speed.gatherer",
        codec: Int(limits::SPEED.0, limits::SPEED.1),
        place: model!(speed_gatherer, at 10),
        read: alone(),
        doc: doc("steps a gatherer moves per tick"),
    },
    &Key {
        name: "agents.speed.generalist",
        codec: Int(limits::SPEED.0, limits::SPEED.1),
        place: model!(speed_generalist, at 11),
        read: alone(),
        doc: doc("steps a generalist moves per tick"),
    },
    &Key {
        name: "tasks.count",
        codec: Int(1, MAX_TASKS),
        place: model!(tasks, at 12),
        read: None,
        doc: doc("tasks present at the start (and at every tick in perpetual mode), m_p")
            .note(", fewer than the free tiles"),
    },
    &Key {
        name: "mission.iterations",
        codec: Int(1, limits::TICKS.1),
        place: model!(iterations, at 13),
        read: alone(),
        doc: doc("ticks in a mission, tau_max"),
    },
    &Key {
        name: "mission.seed",
        codec: Seed,
        place: model!(seed, at 14),
        read: alone(),
        doc: doc("the one seed that determines the whole mission"),
    },
    &Key {
        name: "mission.perpetual",
        codec: Flag,
        place: model!(perpetual, at 15),
        read: alone(),
        doc: doc("respawn a task whenever one is gathered, and forget explored tiles"),
    },
    &Key {
        name: "mission.recovery_window",
        codec: Int(0, limits::TICKS.1),
        place: model!(recovery_window, at 36),
        read: alone(),
        doc: doc(
            "ticks a lost gatherer's tasks wait for it to rejoin before they go back to hidden",
        ),
    },
    &Key {
        name: "reward.hunt",
        codec: Real(Test::NonNegative),
        place: model!(reward_hunt, at 16),
        read: alone(),
        doc: doc("incentive of a hunter for a hunted task, I_h"),
    },
    &Key {
        name: "reward.gather",
        codec: Real(Test::NonNegative),
        place: model!(reward_gather, at 17),
        read: alone(),
        doc: doc("incentive of a gatherer for a gathered task, I_g"),
    },
    &Key {
        name: "reward.extra",
        codec: Real(Test::NonNegative),
        place: model!(reward_extra, at 18),
        read: alone(),
        doc: doc("extra incentive shared by hunter and gatherer, I_ex"),
    },
    &Key {
        name: "hunter.alpha",
        codec: Real(Test::Range(limits::MARGIN.0, limits::MARGIN.1)),
        place: model!(hunter_margins.alpha, at 19),
        read: alone(),
        doc: doc("hunters' CPM scaling alpha_h"),
    },
    &Key {
        name: "hunter.beta",
        codec: Real(Test::Range(limits::MARGIN.0, limits::MARGIN.1)),
        place: model!(hunter_margins.beta, at 20),
        read: alone(),
        doc: doc("hunters' UPM scaling beta_h"),
    },
    &Key {
        name: "hunter.sensing_radius",
        // At least 1.5, so that a hunter always sees its 8 neighbours (distance sqrt 2).
        codec: Real(Test::Range(
            limits::HUNTER_RADIUS.0,
            limits::HUNTER_RADIUS.1,
        )),
        place: model!(hunter_sensing_radius, at 21),
        read: alone(),
        doc: doc("a hunter sees the tiles at Euclidean distance < radius (1.5: its 8 neighbours)"),
    },
    &Key {
        name: "hunter.patience",
        codec: Int(1, limits::PATIENCE.1),
        place: model!(hunter_patience, at 22),
        read: alone(),
        doc: doc("ticks a holding hunter waits for an agreement before it drops the task"),
    },
    &Key {
        name: "hunter.frontier",
        codec: Words(&[
            ("nearest", Frontier::Nearest),
            ("coordinated", Frontier::Coordinated),
        ]),
        place: model!(hunter_frontier, at 23),
        read: alone(),
        doc: doc("nearest frontier, or skip frontiers a lower-id hunter already targets"),
    },
    &Key {
        name: "gatherer.alpha",
        codec: Real(Test::Range(limits::MARGIN.0, limits::MARGIN.1)),
        place: model!(gatherer_margins.alpha, at 24),
        read: alone(),
        doc: doc("gatherers' CPM scaling alpha_g"),
    },
    &Key {
        name: "gatherer.beta",
        codec: Real(Test::Range(limits::MARGIN.0, limits::MARGIN.1)),
        place: model!(gatherer_margins.beta, at 25),
        read: alone(),
        doc: doc("gatherers' UPM scaling beta_g"),
    },
    &Key {
        name: "gatherer.queue",
        codec: Int(limits::QUEUE_OPTIMAL.0, limits::QUEUE_GREEDY.1),
        place: model!(gatherer_queue, at 26),
        read: None,
        doc: doc("tasks a gatherer may hold in its plan, q_max")
            .allowed_is(r#"1..=10 with ordering = "optimal", 1..=64 with "greedy""#),
    },
    &Key {
        name: "gatherer.sensing_radius",
        codec: Real(Test::Positive(limits::GATHERER_RADIUS_MAX)),
        place: model!(gatherer_sensing_radius, at 27),
        read: alone(),
        doc: doc("a gatherer sees the tiles at Euclidean distance < radius (1: its own tile)"),
    },
    &Key {
        name: "gatherer.ordering",
        codec: Words(&[
            ("optimal", PlanOrdering::Optimal),
            ("greedy", PlanOrdering::Greedy),
        ]),
        place: model!(gatherer_ordering, at 28),
        read: alone(),
        doc: doc("order of the plan: shortest open path (Held-Karp), or nearest next"),
    },
    &Key {
        name: "gatherer.cost_model",
        codec: Words(&[
            ("leg", CostModel::Leg),
            ("cumulative", CostModel::Cumulative),
        ]),
        place: model!(gatherer_cost_model, at 29),
        read: alone(),
        doc: doc("a task's cost: the leg of the path ending at it, or the whole distance to it"),
    },
    &Key {
        name: "gatherer.idle",
        codec: Words(&[
            ("stay", IdleBehaviour::Stay),
            ("toward_board", IdleBehaviour::TowardBoard),
        ]),
        place: model!(gatherer_idle, at 30),
        read: alone(),
        doc: doc(
            "a gatherer with an empty plan stays, or steps toward the oldest task on the board",
        ),
    },
    &Key {
        name: "cost.rho_hunter",
        codec: Real(Test::NonNegative),
        place: model!(rho_hunter, at 31),
        read: alone(),
        doc: doc("weight of hunters' costs in the collective cost C_t").note("; not both rho 0"),
    },
    &Key {
        name: "cost.rho_gatherer",
        codec: Real(Test::NonNegative),
        place: model!(rho_gatherer, at 32),
        read: alone(),
        doc: doc("weight of gatherers' (and generalists') costs in C_t").note("; not both rho 0"),
    },
    &Key {
        name: "map.forget_after",
        codec: Int(1, limits::TICKS.1),
        place: model!(forget_after, at 33),
        read: alone(),
        doc: doc("ticks after which an explored tile is unknown again (perpetual mode)"),
    },
    &Key {
        name: "auction.price",
        codec: Words(&[
            ("second", AuctionPrice::Second),
            ("first", AuctionPrice::First),
        ]),
        place: model!(auction_price, at 34),
        read: alone(),
        doc: doc("an auction's price: the second-highest bid (the paper), or the winner's bid"),
    },
    &Key {
        name: "bargain.order",
        codec: Words(&[
            ("random", OfferOrder::Random),
            ("generous_first", OfferOrder::GenerousFirst),
        ]),
        place: model!(bargain_order, at 35),
        read: alone(),
        doc: doc("order of a hunter's three offers: shuffled (the paper), or most generous first"),
    },
    &Key {
        name: "comms.latency_to_hunter",
        codec: Int(limits::LATENCY.0, limits::LATENCY.1),
        place: model!(comms.latency_to_hunter, at 37),
        read: alone(),
        doc: doc(
            "ticks a negotiation message towards a hunter takes (readiness, replies, bids); 0: \
             the same phase",
        ),
    },
    &Key {
        name: "comms.latency_to_gatherer",
        codec: Int(limits::LATENCY.0, limits::LATENCY.1),
        place: model!(comms.latency_to_gatherer, at 38),
        read: alone(),
        doc: doc(
            "ticks a negotiation message towards a gatherer takes (offers, bid requests, \
             awards, regrets)",
        ),
    },
    &Key {
        name: "comms.loss",
        codec: Real(Test::Below(limits::LOSS_BELOW)),
        place: model!(comms.loss, at 39),
        read: alone(),
        doc: doc(
            "probability that a negotiation message is lost (a counter-based draw, the same in \
             every process)",
        ),
    },
    &Key {
        name: "comms.range",
        codec: MaybeReal {
            test: Test::Positive(limits::RANGE_MAX),
            none: "unlimited",
        },
        place: model!(comms.range, at 40),
        read: alone(),
        doc: doc(
            "tiles (Euclidean, between the two agents when it is sent) beyond which a \
             negotiation message is not delivered",
        ),
    },
    &Key {
        name: "comms.board",
        codec: Words(&[
            ("global", BoardScope::Global),
            ("in_range", BoardScope::InRange),
        ]),
        place: model!(comms.board, at 41),
        read: alone(),
        doc: doc(
            "announcements a gatherer considers: all, or only those of hunters within comms.range",
        ),
    },
    &Key {
        name: "comms.timeout",
        codec: Int(limits::COMMS_TIMEOUT.0, limits::COMMS_TIMEOUT.1),
        place: model!(comms.timeout, at 42),
        read: None,
        doc: doc(
            "ticks a party waits for the reply it needs before it gives up (a missing reply is a \
             rejection, a missing bid no bid)",
        )
        .default_is("latency_to_hunter + latency_to_gatherer + 1"),
    },
    &Key {
        name: "runtime.phase_deadline_ms",
        codec: Int64(1, MAX_MS),
        place: runtime!(phase_deadline_ms),
        read: alone(),
        doc: doc(
            "how long the world waits for every live agent to finish a phase before it carries \
             on without the missing ones (and says who missed what)",
        ),
    },
    &Key {
        name: "runtime.join_timeout_ms",
        codec: Int64(1, MAX_MS),
        place: runtime!(join_timeout_ms),
        read: alone(),
        doc: doc(
            "how long the world waits for all agents to join before it names the missing ones \
             and exits",
        ),
    },
    &Key {
        name: "runtime.world_timeout_ms",
        codec: Int64(1, MAX_MS),
        place: runtime!(world_timeout_ms),
        read: alone(),
        doc: doc(
            "how long an agent goes without hearing from its world before it says it is \
             waiting; it leaves only when the world's process is gone (checked every 250 ms \
             while idle)",
        ),
    },
    &Key {
        name: "runtime.spin_us",
        codec: Int64(0, 1_000_000),
        place: runtime!(spin_us),
        read: alone(),
        doc: doc(
            "microseconds the world busy-polls for the agents' replies of a phase before it \
             blocks (0: always block)",
        ),
    },
    &Key {
        name: "runtime.fuse_phases",
        codec: Flag,
        place: runtime!(fuse_phases),
        read: alone(),
        doc: doc(
            "send a phase's results with the previous phase's reply when they need nothing from \
             other agents (same results, fewer round trips); false: one barrier per phase",
        ),
    },
];
