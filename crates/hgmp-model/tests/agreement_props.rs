//! Property: for random margins, incentives and costs, every agreement a bargain or an auction
//! reaches gives both parties U >= 0 (eq. 5) at the negotiated costs, with shares in [0, 1].
//! Every case negotiates, and enough of them agree, or the test fails (never vacuous).

mod common;

use common::{Kit, round};
use hgmp_model::grid::Grid;
use hgmp_model::messages::NegotiationKind;
use hgmp_model::params::{AuctionPrice, Connectivity, Margins, OfferOrder, Params};
use hgmp_model::reasoning::Reasoner;
use proptest::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// Rounding slack for utilities of order 100.
const SLACK: f64 = 1e-9;
/// The task's column on a 1 x 401 line: gatherers sit up to 200 tiles either side.
const TASK_X: u32 = 200;

fn margin() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.0..=1.0f64]
}

fn order() -> impl Strategy<Value = OfferOrder> {
    prop_oneof![Just(OfferOrder::Random), Just(OfferOrder::GenerousFirst)]
}

fn price() -> impl Strategy<Value = AuctionPrice> {
    prop_oneof![Just(AuctionPrice::Second), Just(AuctionPrice::First)]
}

/// Cases that reached an agreement, the property's subject (the others negotiated in vain).
static AGREEMENTS: AtomicU32 = AtomicU32::new(0);
/// The cases proptest runs (its default), each with a negotiation (`prop_assume!`).
const CASES: u32 = 256;
/// Fewer agreements than this and the property was hardly tested (about 94% agree).
const AGREEMENTS_AT_LEAST: u32 = CASES / 2;

#[test]
fn agreements_are_profitable_for_both_parties() {
    every_case();
    let n = AGREEMENTS.load(Relaxed);
    assert!(
        n >= AGREEMENTS_AT_LEAST,
        "only {n} of {CASES} negotiations reached an agreement: the strategies no longer test \
         the property (at least {AGREEMENTS_AT_LEAST} wanted)"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// One case (a plain function: the test above runs it and counts the agreements).
    fn every_case(
        (ah, bh, ag, bg) in (margin(), margin(), margin(), margin()),
        (ih, ig, iex) in (1.0..200.0f64, 1.0..200.0f64, 0.0..200.0f64),
        hunter_frac in 0.0..1.2f64,
        gatherers in prop::collection::vec((0.0..1.2f64, any::<bool>()), 1..=4),
        bargain_order in order(),
        auction_price in price(),
        seed in 0..1_000u64,
    ) {
        let mut p = Params::paper();
        p.grid_width = 2 * TASK_X + 1;
        p.grid_height = 1;
        p.seed = seed;
        p.reward_hunt = ih;
        p.reward_gather = ig;
        p.reward_extra = iex;
        p.hunter_margins = Margins { alpha: ah, beta: bh };
        p.gatherer_margins = Margins { alpha: ag, beta: bg };
        p.bargain_order = bargain_order;
        p.auction_price = auction_price;
        // Costs as fractions of R_u (beyond 1: state 3), so that most cases negotiate.
        let rh = Reasoner::new(p.hunter_margins, ih, iex);
        let rg = Reasoner::new(p.gatherer_margins, ig, iex);
        let hunter_cost = hunter_frac * rh.uncertainty_radius();
        let offsets: Vec<i32> = gatherers
            .iter()
            .map(|&(f, left)| {
                let d = (f * rg.uncertainty_radius()).round().min(TASK_X as f64) as i32;
                if left { -d } else { d }
            })
            .collect();
        let kit = Kit::with_grid(p.clone(), Grid::open(p.grid_width, 1, Connectivity::Four));
        let task_tile = kit.tile(TASK_X, 0);
        let mut h = kit.holding_hunter(0, 0, task_tile, hunter_cost, 1, task_tile);
        let mut gs: Vec<_> = offsets
            .iter()
            .enumerate()
            .map(|(i, &o)| kit.gatherer_at(i as u32, 0, kit.tile(TASK_X.wrapping_add_signed(o), 0)))
            .collect();
        let r = round(&mut h, &mut gs, 0);
        prop_assume!(r.report.is_some(), "no negotiation");
        let report = r.report.unwrap();
        let kind = if r.readiness.len() == 1 { NegotiationKind::Bargain } else { NegotiationKind::Auction };
        prop_assert_eq!(report.kind, kind);
        let Some(a) = report.agreement else {
            prop_assert_eq!(h.held_task(), Some(1));
            return Ok(());
        };
        prop_assert!((0.0..=1.0).contains(&a.share_hunter), "P^h = {}", a.share_hunter);
        prop_assert!((0.0..=1.0).contains(&a.share_gatherer), "P^g = {}", a.share_gatherer);
        prop_assert!((a.share_hunter + a.share_gatherer - 1.0).abs() <= 1e-12);
        // The gatherer's cost is its path distance to the task (leg model, nothing moved yet).
        let gatherer_cost = offsets[a.gatherer as usize].unsigned_abs() as f64;
        let uh = rh.utility(a.share_hunter, hunter_cost);
        let ug = rg.utility(a.share_gatherer, gatherer_cost);
        prop_assert!(uh >= -SLACK, "U_h = {uh} at c^h = {hunter_cost}, P^h = {}", a.share_hunter);
        prop_assert!(ug >= -SLACK, "U_g = {ug} at c^g = {gatherer_cost}, P^g = {}", a.share_gatherer);
        prop_assert_eq!(h.held_task(), None);
        prop_assert_eq!(gs[a.gatherer as usize].plan().len(), 1);
        for g in &gs {
            if g.id() != a.gatherer {
                prop_assert!(g.plan().is_empty());
            }
        }
        AGREEMENTS.fetch_add(1, Relaxed);
    }
}
