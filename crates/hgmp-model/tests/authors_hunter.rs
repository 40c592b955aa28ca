//! The authors' hunter (SPEC section 3): patience as one budget per hunter, which a sale does
//! not refill and a drop does (`hunter.patience_scope = "hunter"`), and a hunter that holds its
//! task off the board after a negotiation with no agreement (`board.after_failure = "hide"`).

mod common;

use common::{Kit, obs, offered, round, unit_params};
use hgmp_model::error::ProtocolError;
use hgmp_model::hunter::Hunter;
use hgmp_model::messages::{DropReason, Readiness};
use hgmp_model::params::{AfterFailure, OfferOrder, Params, PatienceScope};

/// Hunter cost 14 (R_c = 10, beta I_ex = 10): offers 0.6, 0.3, 0, most generous first.
const COST: f64 = 14.0;
const TASK: u32 = 11;

fn params(scope: PatienceScope, after: AfterFailure) -> Params {
    let mut p = unit_params();
    p.hunter_patience = 10;
    p.hunter_patience_scope = scope;
    p.board_after_failure = after;
    p.bargain_order = OfferOrder::GenerousFirst;
    p
}

/// Observe `tick` standing still and announce: the tick it dropped its task in, if it did.
fn wait(h: &mut Hunter, tick: u32, odometer: f64) -> Option<DropReason> {
    h.handle_observation(&obs(tick, h.tile(), odometer))
        .unwrap();
    let out = h.poll_announce(tick);
    assert_eq!(
        out.announcement.is_some(),
        out.drop.is_none() && h.held_task().is_some()
    );
    out.drop.map(|d| d.reason)
}

/// A hunter that takes TASK at tick 0, sells it at tick 3 (a gatherer 12 tiles from the task
/// accepts the first offer), takes task 12 at tick 5: the tick it drops task 12, then the
/// tick it drops task 13, taken at tick 20.
fn drop_ticks(scope: PatienceScope) -> (u32, u32) {
    let kit = Kit::new(params(scope, AfterFailure::Announce));
    let tile = kit.tile(10, 9);
    let mut h = kit.holding_hunter(0, 0, tile, COST, TASK, kit.tile(10, 10));
    assert_eq!(h.poll_announce(0).drop, None);
    for tick in 1..3 {
        assert_eq!(wait(&mut h, tick, COST), None);
    }
    h.handle_observation(&obs(3, tile, COST)).unwrap();
    let mut gs = [kit.gatherer_at(0, 3, kit.tile(0, 8))];
    let r = round(&mut h, &mut gs, 3);
    assert!(
        r.report.and_then(|r| r.agreement).is_some(),
        "sold at tick 3"
    );
    assert_eq!(h.held_task(), None);
    let o = offered(obs(5, tile, COST + 2.0), 12, kit.tile(11, 9));
    h.handle_observation(&o).unwrap();
    let mut first = None;
    for tick in 5..20 {
        if wait(&mut h, tick, COST + 2.0) == Some(DropReason::Patience) {
            first = Some(tick);
            break;
        }
    }
    let o = offered(obs(20, tile, COST + 3.0), 13, kit.tile(11, 9));
    h.handle_observation(&o).unwrap();
    let mut second = None;
    for tick in 20..40 {
        if wait(&mut h, tick, COST + 3.0) == Some(DropReason::Patience) {
            second = Some(tick);
            break;
        }
    }
    (first.expect("dropped"), second.expect("dropped"))
}

#[test]
fn a_sale_keeps_the_ticks_waited_on_the_hunters_patience_and_a_drop_clears_them() {
    // Patience 10. Per task: task 12, taken at 5, is dropped at 15; task 13 at 30.
    assert_eq!(drop_ticks(PatienceScope::Task), (15, 30));
    // Per hunter: the 3 ticks it held TASK (0, 1, 2; sold at 3) count, so task 12 goes at 12;
    // the drop sets the budget back, so task 13 has all 10 ticks again.
    assert_eq!(drop_ticks(PatienceScope::Hunter), (12, 30));
}

/// A hunter holding TASK that bargained in vain at tick 0 (a gatherer 17 tiles from the task
/// rejects every offer).
fn failed_bargain(after: AfterFailure) -> (Kit, Hunter) {
    let kit = Kit::new(params(PatienceScope::Task, after));
    let mut h = kit.holding_hunter(0, 0, kit.tile(10, 9), COST, TASK, kit.tile(10, 10));
    let mut gs = [kit.gatherer_at(0, 0, kit.tile(0, 3))];
    let r = round(&mut h, &mut gs, 0);
    let report = r.report.expect("a report");
    assert_eq!((report.offers_rejected, report.agreement), (3, None));
    (kit, h)
}

#[test]
fn after_a_failed_negotiation_the_hunter_holds_its_task_off_the_board() {
    let (_, mut announcing) = failed_bargain(AfterFailure::Announce);
    announcing
        .handle_observation(&obs(1, announcing.tile(), COST))
        .unwrap();
    assert!(announcing.poll_announce(1).announcement.is_some());

    let (_, mut h) = failed_bargain(AfterFailure::Hide);
    for tick in 1..10 {
        h.handle_observation(&obs(tick, h.tile(), COST)).unwrap();
        let out = h.poll_announce(tick);
        assert_eq!((out.announcement, out.drop), (None, None), "tick {tick}");
        assert_eq!(h.held_task(), Some(TASK));
        assert!(
            h.poll_step(tick).tiles.is_empty(),
            "it still stands on its task"
        );
        // Nobody can ask for a task that is not on the board.
        let r = Readiness {
            gatherer: 1,
            hunter: 0,
            task: TASK,
        };
        assert_eq!(
            h.handle_readiness(&r),
            Err(ProtocolError::NotHolding { task: TASK })
        );
        assert!(!h.begin_negotiation());
    }
    // Until its patience runs out: then it drops the task and explores.
    assert_eq!(wait(&mut h, 10, COST), Some(DropReason::Patience));
    assert_eq!(h.held_task(), None);
    assert!(!h.poll_step(10).tiles.is_empty());
}
