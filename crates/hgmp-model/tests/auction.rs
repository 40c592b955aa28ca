//! Sealed-bid auctions with two or more ready gatherers (SPEC section 5, eqs. 9-11): bids, the
//! winner, second and first price, the reserve, ties, beta = 0, awards, regrets and plans.

mod common;

use common::{Kit, Round, close, round, unit_params};
use hgmp_model::gatherer::Gatherer;
use hgmp_model::hunter::Hunter;
use hgmp_model::messages::{GathererResponse, HunterRequest, NegotiationKind};
use hgmp_model::params::{AuctionPrice, Margins, Params};
use hgmp_model::rng::{self, Stream};
use rand::RngExt;
use std::collections::BTreeSet;

const TASK: u32 = 4;

/// A hunter with cost `hunter_cost` holding TASK at (10, 10), and gatherers at the given path
/// distances from it (R_c = 10, beta I_ex = 10: a gatherer at distance d in 10..=20 bids
/// 1 - (d - 10) / 10).
fn setup(p: Params, hunter_cost: f64, dists: &[u32]) -> (Hunter, Vec<Gatherer>) {
    let kit = Kit::new(p);
    let h = kit.holding_hunter(0, 0, kit.tile(10, 9), hunter_cost, TASK, kit.tile(10, 10));
    let gs = dists
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            // Left along row 10 then up column 0, or right and down for odd ids.
            let tile = if i % 2 == 0 {
                kit.tile(10 - d.min(10), 10 - d.saturating_sub(10))
            } else {
                kit.tile(10 + d.min(9), 10 + d.saturating_sub(9))
            };
            kit.gatherer_at(i as u32, 0, tile)
        })
        .collect();
    (h, gs)
}

fn priced(price: AuctionPrice, seed: u64) -> Params {
    let mut p = unit_params();
    p.auction_price = price;
    p.seed = seed;
    p
}

fn bids(r: &Round) -> Vec<(u32, f64)> {
    r.exchanges
        .iter()
        .filter_map(|e| match e.response {
            GathererResponse::Bid(b) => Some((e.gatherer, b)),
            _ => None,
        })
        .collect()
}

#[test]
fn highest_bid_wins_at_the_second_price_and_everyone_is_told() {
    // Bids: gatherer 0 at 12 -> 0.8, gatherer 1 at 15 -> 0.5. Hunter cost 5: reserve 0.
    let (mut h, mut gs) = setup(priced(AuctionPrice::Second, 0), 5.0, &[12, 15]);
    let r = round(&mut h, &mut gs, 0);
    let b = bids(&r);
    assert_eq!(b.len(), 2);
    assert!(
        b[0].0 == 0 && close(b[0].1, 0.8) && b[1].0 == 1 && close(b[1].1, 0.5),
        "{b:?}"
    );
    let reqs: Vec<(u32, HunterRequest)> = r
        .exchanges
        .iter()
        .map(|e| (e.gatherer, e.request))
        .collect();
    assert_eq!(reqs[0], (0, HunterRequest::BidRequest { task: TASK }));
    assert_eq!(reqs[1], (1, HunterRequest::BidRequest { task: TASK }));
    assert!(
        matches!(reqs[2], (0, HunterRequest::Award { task: TASK, share_gatherer }) if close(share_gatherer, 0.5))
    );
    assert_eq!(reqs[3], (1, HunterRequest::Regret { task: TASK }));
    assert_eq!(r.exchanges[2].response, GathererResponse::Ack);
    assert_eq!(r.exchanges[3].response, GathererResponse::Ack);
    let report = r.report.expect("a report");
    assert_eq!(report.kind, NegotiationKind::Auction);
    assert_eq!(report.participants, vec![0, 1]);
    let a = report.agreement.expect("sold");
    assert_eq!((a.gatherer, a.kind), (0, NegotiationKind::Auction));
    assert!(close(a.share_hunter, 0.5) && close(a.share_gatherer, 0.5));
    assert!(close(a.share_hunter + a.share_gatherer, 1.0));
    assert_eq!(h.held_task(), None);
    // The winner plans the task with its share; the loser does not.
    assert_eq!(
        gs[0]
            .plan()
            .iter()
            .map(|e| (e.task, e.share))
            .collect::<Vec<_>>(),
        vec![(TASK, a.share_gatherer)]
    );
    assert!(gs[1].plan().is_empty());
}

#[test]
fn second_price_is_the_second_highest_of_three_bids() {
    // Bids 0.8 (g0), 0.5 (g1), 0.9 (g2): g2 wins and concedes 0.8.
    let (mut h, mut gs) = setup(priced(AuctionPrice::Second, 0), 5.0, &[12, 15, 11]);
    let r = round(&mut h, &mut gs, 0);
    let a = r.report.and_then(|r| r.agreement).expect("sold");
    assert_eq!(a.gatherer, 2);
    assert!(close(a.share_hunter, 0.8) && close(a.share_gatherer, 0.2));
    assert_eq!(
        gs.iter().map(|g| g.plan().len()).collect::<Vec<_>>(),
        vec![0, 0, 1]
    );
}

#[test]
fn first_price_books_the_winners_own_bid() {
    let (mut h, mut gs) = setup(priced(AuctionPrice::First, 0), 5.0, &[12, 15]);
    let r = round(&mut h, &mut gs, 0);
    let a = r.report.and_then(|r| r.agreement).expect("sold");
    assert_eq!(a.gatherer, 0);
    assert!(close(a.share_hunter, 0.8) && close(a.share_gatherer, 0.2));
}

#[test]
fn reserve_not_met_regrets_every_bidder_and_the_hunter_keeps_the_task() {
    // Hunter cost 17: reserve L_low^h = 0.7. Second price 0.5 < 0.7: no sale.
    let (mut h, mut gs) = setup(priced(AuctionPrice::Second, 0), 17.0, &[12, 15]);
    let r = round(&mut h, &mut gs, 0);
    let notices: Vec<(u32, HunterRequest, GathererResponse)> = r.exchanges[2..]
        .iter()
        .map(|e| (e.gatherer, e.request, e.response))
        .collect();
    assert_eq!(
        notices,
        vec![
            (
                0,
                HunterRequest::Regret { task: TASK },
                GathererResponse::Ack
            ),
            (
                1,
                HunterRequest::Regret { task: TASK },
                GathererResponse::Ack
            ),
        ]
    );
    let report = r.report.expect("a report");
    assert_eq!(
        (report.kind, report.agreement),
        (NegotiationKind::Auction, None)
    );
    assert_eq!(h.held_task(), Some(TASK));
    assert!(gs.iter().all(|g| g.plan().is_empty()));
    // First price: the winner's 0.8 clears the same reserve.
    let (mut h, mut gs) = setup(priced(AuctionPrice::First, 0), 17.0, &[12, 15]);
    let a = round(&mut h, &mut gs, 0)
        .report
        .and_then(|r| r.agreement)
        .expect("sold");
    assert!(a.gatherer == 0 && close(a.share_hunter, 0.8));
}

#[test]
fn reserve_met_exactly_sells() {
    // Hunter cost 15: reserve 0.5; second price 0.5 (gatherer 1 at 15) meets it.
    let (mut h, mut gs) = setup(priced(AuctionPrice::Second, 0), 15.0, &[12, 15]);
    let a = round(&mut h, &mut gs, 0)
        .report
        .and_then(|r| r.agreement)
        .expect("sold");
    assert!(a.gatherer == 0 && close(a.share_hunter, 0.5));
}

#[test]
fn ties_between_highest_bids_are_broken_by_the_hunters_stream() {
    let mut winners = BTreeSet::new();
    for seed in 0..24 {
        let run = || {
            // Both at distance 12: both bid 0.8; gatherer 2 at 15 bids 0.5.
            let (mut h, mut gs) = setup(priced(AuctionPrice::Second, seed), 5.0, &[12, 12, 15]);
            let a = round(&mut h, &mut gs, 0)
                .report
                .and_then(|r| r.agreement)
                .expect("sold");
            let planned: Vec<u32> = gs
                .iter()
                .filter(|g| !g.plan().is_empty())
                .map(|g| g.id())
                .collect();
            assert_eq!(planned, vec![a.gatherer]);
            a
        };
        let a = run();
        assert_eq!(a, run(), "same seed, same winner");
        // The price is the tie itself.
        assert!(close(a.share_hunter, 0.8) && close(a.share_gatherer, 0.2));
        // The first draw of hunter 0's stream picks one of the two tied bidders.
        let pick = rng::stream(seed, Stream::Hunter(0)).random_range(0..2u32);
        assert_eq!(a.gatherer, pick, "seed {seed}");
        winners.insert(a.gatherer);
    }
    assert_eq!(
        winners,
        BTreeSet::from([0, 1]),
        "both tied bidders win for some seed"
    );
}

#[test]
fn beta_zero_gatherers_bid_everything_or_stay_out() {
    // Gatherer beta = 0: interval [0, 1] when c <= R_c = 10 (bid 1), empty above (no readiness).
    let mut p = priced(AuctionPrice::Second, 3);
    p.gatherer_margins = Margins {
        alpha: 1.0,
        beta: 0.0,
    };
    let (mut h, mut gs) = setup(p.clone(), 5.0, &[10, 7, 11]);
    let r = round(&mut h, &mut gs, 0);
    assert_eq!(
        r.readiness.iter().map(|r| r.gatherer).collect::<Vec<_>>(),
        vec![0, 1]
    );
    assert_eq!(bids(&r), vec![(0, 1.0), (1, 1.0)]);
    let a = r.report.and_then(|r| r.agreement).expect("sold");
    // A tie at 1: the hunter gets all of I_ex, the gatherer still profits from alpha I_g.
    assert_eq!((a.share_hunter, a.share_gatherer), (1.0, 0.0));
    assert!(gs[2].plan().is_empty());
    // Only one of them can take it: a bargain, which it accepts whatever the offer.
    let (mut h, mut gs) = setup(p, 5.0, &[11, 10]);
    let r = round(&mut h, &mut gs, 0);
    assert_eq!(r.readiness.len(), 1);
    let report = r.report.expect("a report");
    assert_eq!(report.kind, NegotiationKind::Bargain);
    assert_eq!(
        (report.offers_sent, report.agreement.map(|a| a.gatherer)),
        (1, Some(1))
    );
}

#[test]
fn beta_zero_hunter_has_reserve_zero() {
    // Hunter beta = 0 and c <= R_c: interval [0, 1], so any price sells, even 0.
    let mut p = priced(AuctionPrice::Second, 0);
    p.hunter_margins = Margins {
        alpha: 1.0,
        beta: 0.0,
    };
    let (mut h, mut gs) = setup(p, 10.0, &[20, 20]);
    let r = round(&mut h, &mut gs, 0);
    assert_eq!(bids(&r), vec![(0, 0.0), (1, 0.0)]);
    let a = r.report.and_then(|r| r.agreement).expect("sold at 0");
    assert_eq!((a.share_hunter, a.share_gatherer), (0.0, 1.0));
}
