//! Bargaining with one ready gatherer (SPEC section 5, Algorithm 1), driven through real Hunter
//! and Gatherer state machines: the three offers, their order, acceptance and failure.

mod common;

use common::{Kit, close, obs, round, unit_params};
use hgmp_model::messages::{GathererResponse, HunterRequest, NegotiationKind};
use hgmp_model::params::{OfferOrder, Params};
use hgmp_model::rng::{self, Stream};
use rand::seq::SliceRandom;
use std::collections::BTreeSet;

/// Hunter cost 14 (R_c = 10, beta I_ex = 10): L_low^h = 0.4, offers 0.6, 0.3, 0.
const HUNTER_COST: f64 = 14.0;
const TASK: u32 = 11;

/// A hunter holding TASK at (10, 10) with cost 14, and a gatherer at path distance `dist` from
/// it (so its cost, hence L_low^g, is known), both observed at tick 0.
fn setup(
    p: Params,
    dist: u32,
) -> (
    Kit,
    hgmp_model::hunter::Hunter,
    hgmp_model::gatherer::Gatherer,
) {
    let kit = Kit::new(p);
    let task_tile = kit.tile(10, 10);
    let h = kit.holding_hunter(0, 0, kit.tile(10, 9), HUNTER_COST, TASK, task_tile);
    let g = kit.gatherer_at(
        0,
        0,
        kit.tile(10 - dist.min(10), 10 - dist.saturating_sub(10)),
    );
    (kit, h, g)
}

fn with_order(order: OfferOrder, seed: u64) -> Params {
    let mut p = unit_params();
    p.bargain_order = order;
    p.seed = seed;
    p
}

#[test]
fn offers_are_low_midpoint_up_sent_generous_first() {
    // Gatherer cost 17: L_low^g = 0.7, above every offer: all three are rejected.
    let (_, mut h, g) = setup(with_order(OfferOrder::GenerousFirst, 0), 17);
    let mut gs = [g];
    let r = round(&mut h, &mut gs, 0);
    assert_eq!(r.readiness.len(), 1);
    let offers = r.offers();
    assert_eq!(offers.len(), 3);
    for (got, want) in offers.iter().zip([0.6, 0.3, 0.0]) {
        assert!(close(*got, want), "offers {offers:?}");
    }
    for (k, e) in r.exchanges.iter().enumerate() {
        assert!(
            matches!(e.request, HunterRequest::Offer { task: TASK, index, .. } if index as usize == k)
        );
        assert_eq!(e.response, GathererResponse::Reject);
    }
    let report = r.report.expect("a report");
    assert_eq!(report.kind, NegotiationKind::Bargain);
    assert_eq!(report.participants, vec![0]);
    assert_eq!((report.offers_sent, report.offers_rejected), (3, 3));
    assert_eq!(report.agreement, None);
    // No agreement: the hunter still holds the task and announces it again next tick.
    assert_eq!(h.held_task(), Some(TASK));
    assert!(gs[0].plan().is_empty());
    h.handle_observation(&obs(1, h.tile(), HUNTER_COST))
        .unwrap();
    let a = h.poll_announce(1).announcement.expect("announced again");
    assert_eq!((a.task, a.first_posted, a.cost), (TASK, 0, HUNTER_COST));
}

#[test]
fn acceptance_is_an_agreement_whose_shares_sum_to_one() {
    // Gatherer cost 12: L_low^g = 0.2; generous first, so the first offer (0.6) is accepted.
    let (kit, mut h, g) = setup(with_order(OfferOrder::GenerousFirst, 0), 12);
    let mut gs = [g];
    let r = round(&mut h, &mut gs, 0);
    assert_eq!(r.exchanges.len(), 1);
    assert_eq!(r.exchanges[0].response, GathererResponse::Accept);
    let report = r.report.expect("a report");
    assert_eq!((report.offers_sent, report.offers_rejected), (1, 0));
    let a = report.agreement.expect("an agreement");
    assert_eq!(
        (a.hunter, a.gatherer, a.task, a.kind),
        (0, 0, TASK, NegotiationKind::Bargain)
    );
    assert!(close(a.share_gatherer, 0.6) && close(a.share_hunter, 0.4));
    assert_eq!(a.share_hunter + a.share_gatherer, 1.0);
    // The hunter is free again; the gatherer has the task in its plan with its share.
    assert_eq!(h.held_task(), None);
    assert_eq!(gs[0].plan().len(), 1);
    assert_eq!(
        (gs[0].plan()[0].task, gs[0].plan()[0].share),
        (TASK, a.share_gatherer)
    );
    h.handle_observation(&obs(1, h.tile(), HUNTER_COST))
        .unwrap();
    let out = h.poll_announce(1);
    assert_eq!((out.announcement, out.drop), (None, None));
    assert_eq!(h.poll_step(1).tiles.len(), 1);
    // The cost counter restarted at the detection: the next task costs the distance since.
    let next = common::offered(obs(2, h.tile(), HUNTER_COST + 5.0), 12, kit.tile(0, 0));
    h.handle_observation(&next).unwrap();
    assert_eq!(h.poll_announce(2).announcement.map(|a| a.cost), Some(5.0));
}

#[test]
fn gatherer_accepts_the_first_offer_inside_its_interval() {
    // L_low^g = 0.2: it rejects 0 and accepts the first of 0.6 and 0.3 that comes.
    let mut accepted = BTreeSet::new();
    for seed in 0..24 {
        let (_, mut h, g) = setup(with_order(OfferOrder::Random, seed), 12);
        let mut gs = [g];
        let r = round(&mut h, &mut gs, 0);
        let offers = r.offers();
        let first_inside = offers
            .iter()
            .position(|&o| o >= 0.2)
            .expect("one offer is inside");
        assert_eq!(
            offers.len(),
            first_inside + 1,
            "stops at the first acceptance: {offers:?}"
        );
        for e in &r.exchanges[..first_inside] {
            assert_eq!(e.response, GathererResponse::Reject);
        }
        assert_eq!(r.exchanges[first_inside].response, GathererResponse::Accept);
        let report = r.report.expect("a report");
        assert_eq!(report.offers_rejected as usize, first_inside);
        let a = report.agreement.expect("an agreement");
        assert_eq!(a.share_gatherer, offers[first_inside]);
        accepted.insert((a.share_gatherer * 10.0).round() as u32);
    }
    assert_eq!(
        accepted,
        BTreeSet::from([3, 6]),
        "both acceptable offers come first for some seed"
    );
}

#[test]
fn random_order_is_a_permutation_drawn_from_the_hunters_stream() {
    // The offers as sent to a gatherer that rejects all of them (cost 17).
    let sent = |order: OfferOrder, seed: u64| {
        let kit = Kit::new(with_order(order, seed));
        let (tile, task_tile) = (kit.tile(10, 9), kit.tile(10, 10));
        let mut h = kit.holding_hunter(1, 0, tile, HUNTER_COST, TASK, task_tile);
        let mut gs = [kit.gatherer_at(0, 0, kit.tile(3, 0))];
        round(&mut h, &mut gs, 0).offers()
    };
    let mut seen = BTreeSet::new();
    for seed in 0..16 {
        let got = sent(OfferOrder::Random, seed);
        assert_eq!(got, sent(OfferOrder::Random, seed), "same seed, same order");
        // The generous-first offers, shuffled with hunter 1's own stream of this seed.
        let mut want = sent(OfferOrder::GenerousFirst, seed);
        want.shuffle(&mut rng::stream(seed, Stream::Hunter(1)));
        assert_eq!(got, want, "seed {seed}");
        seen.insert(
            got.iter()
                .map(|o| (o * 10.0).round() as u32)
                .collect::<Vec<_>>(),
        );
    }
    assert!(seen.len() > 1, "more than one order over seeds: {seen:?}");
}
