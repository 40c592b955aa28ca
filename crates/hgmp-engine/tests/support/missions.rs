//! Small random missions over every knob of the model, as a proptest strategy. The engine's
//! property tests draw from it, and so does the soak of the binary (bin/hgmp/tests/soak.rs,
//! which includes this file), so that both explore the same missions.

use hgmp_model::params::*;
use proptest::prelude::*;

/// Small random missions over every knob.
pub fn params() -> impl Strategy<Value = Params> {
    (
        (
            6u32..30,
            6u32..30,
            prop::bool::ANY,
            0.0f64..0.3,
            1u32..5,
            1u32..4,
            1u32..15,
            30u32..150,
        ),
        (
            1u32..7,
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
        ),
        (
            0.0f64..1.0,
            0.0f64..1.0,
            0.0f64..1.0,
            0.0f64..1.0,
            1u32..40,
            prop::bool::ANY,
            1u32..3,
            any::<u64>(),
        ),
        (prop::bool::ANY, prop::bool::ANY, 5u32..200, prop::bool::ANY),
        // The authors' exploration, holding and count (SPEC section 3).
        (
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
            prop::bool::ANY,
        ),
    )
        .prop_map(|(a, b, c, d, e)| {
            let (w, h, eight, density, hunters, gatherers, tasks, iterations) = a;
            let (queue, greedy, cumulative, toward, first, generous, coordinated) = b;
            let (ha, hb, ga, gb, patience, perpetual, speed, seed) = c;
            let (single, border, forget, obstacles) = d;
            let mut p = Params::paper();
            p.grid_width = w;
            p.grid_height = h;
            p.connectivity = if eight {
                Connectivity::Eight
            } else {
                Connectivity::Four
            };
            p.obstacles = if obstacles {
                Obstacles::Random { density }
            } else {
                Obstacles::None
            };
            p.hunters = hunters;
            p.gatherers = gatherers;
            p.generalists = hunters + gatherers;
            p.tasks = tasks.min(w * h / 4).max(1);
            p.iterations = iterations;
            p.gatherer_queue = queue;
            p.gatherer_ordering = if greedy {
                PlanOrdering::Greedy
            } else {
                PlanOrdering::Optimal
            };
            p.gatherer_cost_model = if cumulative {
                CostModel::Cumulative
            } else {
                CostModel::Leg
            };
            p.gatherer_idle = if toward {
                IdleBehaviour::TowardBoard
            } else {
                IdleBehaviour::Stay
            };
            p.auction_price = if first {
                AuctionPrice::First
            } else {
                AuctionPrice::Second
            };
            p.bargain_order = if generous {
                OfferOrder::GenerousFirst
            } else {
                OfferOrder::Random
            };
            p.hunter_frontier = if coordinated {
                Frontier::Coordinated
            } else {
                Frontier::Nearest
            };
            p.hunter_margins = Margins {
                alpha: ha,
                beta: hb,
            };
            p.gatherer_margins = Margins {
                alpha: ga,
                beta: gb,
            };
            p.hunter_patience = patience;
            p.perpetual = perpetual;
            p.speed_hunter = speed;
            p.speed_gatherer = speed;
            p.speed_generalist = speed;
            p.seed = seed;
            p.scheme = if single {
                Scheme::SingleType
            } else {
                Scheme::HunterGatherer
            };
            p.start = if border {
                StartPlacement::Border
            } else {
                StartPlacement::Random
            };
            p.forget_after = forget;
            let (rings, rim, per_hunter, hide, agreements) = e;
            if rings {
                p.hunter_frontier_search = FrontierSearch::Rings;
            }
            if rim {
                p.hunter_frontier_kind = FrontierKind::Rim;
            }
            if per_hunter {
                p.hunter_patience_scope = PatienceScope::Hunter;
            }
            if hide {
                p.board_after_failure = AfterFailure::Hide;
            }
            if agreements {
                p.authors_count = AuthorsCount::Agreements;
            }
            p
        })
}
