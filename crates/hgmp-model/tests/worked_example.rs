//! The worked example of SPEC section 5 (the paper's section 4.1) driven through a Hunter and a
//! Gatherer: I = 10, all alpha = beta = 1, c^h = 8, c^g = 10; offers {1, 0.5, 0}, any accepted.

mod common;

use common::{Kit, round, unit_params};
use hgmp_model::messages::{GathererResponse, NegotiationKind};
use hgmp_model::params::OfferOrder;
use hgmp_model::reasoning::Reasoner;
use std::collections::BTreeSet;

#[test]
fn worked_example_through_the_state_machines() {
    let mut accepted = BTreeSet::new();
    for seed in 0..16 {
        let mut p = unit_params();
        p.seed = seed;
        p.bargain_order = OfferOrder::Random;
        let kit = Kit::new(p.clone());
        let task_tile = kit.tile(10, 10);
        // Hunter: c^h = 8, moved 8 before detecting the task.
        let mut h = kit.holding_hunter(0, 0, kit.tile(10, 11), 8.0, 1, task_tile);
        // Gatherer: c^g = 10, path distance 10 from the task.
        let mut gs = [kit.gatherer_at(0, 0, kit.tile(4, 6))];
        let r = round(&mut h, &mut gs, 0);
        let ann = r.announcement.expect("announced");
        assert_eq!((ann.cost, ann.tile), (8.0, task_tile));
        assert_eq!(
            r.readiness.len(),
            1,
            "c^g = 10 is state 2 at its boundary, not state 3"
        );
        // The gatherer's L_low^g = 0: it accepts whichever offer comes first.
        assert_eq!(r.exchanges.len(), 1);
        assert_eq!(r.exchanges[0].response, GathererResponse::Accept);
        let report = r.report.expect("a report");
        assert_eq!(
            (report.kind, report.offers_sent, report.offers_rejected),
            (NegotiationKind::Bargain, 1, 0)
        );
        let a = report.agreement.expect("an agreement");
        assert!(
            [1.0, 0.5, 0.0].contains(&a.share_gatherer),
            "offer {}",
            a.share_gatherer
        );
        assert_eq!(a.share_hunter + a.share_gatherer, 1.0);
        // The equations, not the prose: U_g = 10 P^g >= 0, U_h = 2 + 10 P^h > 0.
        let rg = Reasoner::new(p.gatherer_margins, p.reward_gather, p.reward_extra);
        let rh = Reasoner::new(p.hunter_margins, p.reward_hunt, p.reward_extra);
        assert_eq!(rg.utility(a.share_gatherer, 10.0), 10.0 * a.share_gatherer);
        assert_eq!(rh.utility(a.share_hunter, 8.0), 2.0 + 10.0 * a.share_hunter);
        assert_eq!(gs[0].plan()[0].share, a.share_gatherer);
        accepted.insert((a.share_gatherer * 2.0) as u32);
    }
    // Over seeds every one of the three offers comes first and is accepted.
    assert_eq!(accepted, BTreeSet::from([0, 1, 2]));
}

#[test]
fn worked_example_generous_first_gives_the_gatherer_everything() {
    let mut p = unit_params();
    p.bargain_order = OfferOrder::GenerousFirst;
    let kit = Kit::new(p);
    let mut h = kit.holding_hunter(0, 0, kit.tile(10, 11), 8.0, 1, kit.tile(10, 10));
    let mut gs = [kit.gatherer_at(0, 0, kit.tile(4, 6))];
    let r = round(&mut h, &mut gs, 0);
    // The most generous offer, P^g = 1 - L_low^h = 1, comes first and is accepted.
    assert_eq!(r.offers(), vec![1.0]);
    let a = r.report.and_then(|r| r.agreement).expect("an agreement");
    assert_eq!((a.share_gatherer, a.share_hunter), (1.0, 0.0));
}
