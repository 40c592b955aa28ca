//! The hunter's own states (SPEC section 3): taking an offered task at its hunting cost,
//! announcing it, dropping it (patience, state 3), standing still, and phase 1-3 protocol errors.

mod common;

use common::{Kit, obs, offered, unit_params};
use hgmp_model::error::ProtocolError;
use hgmp_model::messages::{AgentId, Announcement, Drop, DropReason, GathererResponse, Readiness};
use hgmp_model::params::Margins;

#[test]
fn takes_the_offered_task_at_the_distance_since_the_previous_detection() {
    let mut p = unit_params();
    p.hunter_patience = 2;
    let kit = Kit::new(p);
    let mut h = kit.hunter(0);
    h.handle_observation(&obs(0, kit.tile(5, 5), 0.0)).unwrap();
    assert_eq!(h.held_task(), None);
    // Tick 3, three steps moved since the start: the hunting cost is 3.
    let o = offered(obs(3, kit.tile(8, 5), 3.0), 7, kit.tile(8, 6));
    h.handle_observation(&o).unwrap();
    assert_eq!(h.held_task(), Some(7));
    let out = h.poll_announce(3);
    let expected = Announcement {
        hunter: 0,
        task: 7,
        tile: kit.tile(8, 6),
        cost: 3.0,
        first_posted: 3,
    };
    assert_eq!(out.announcement, Some(expected));
    assert_eq!(out.drop, None);
    // Patience 2: dropped at tick 5. The next detection (odometer 3 -> 7) costs 4, not 7.
    h.handle_observation(&obs(4, kit.tile(8, 5), 3.0)).unwrap();
    assert!(h.poll_announce(4).announcement.is_some());
    h.handle_observation(&obs(5, kit.tile(8, 5), 3.0)).unwrap();
    assert!(h.poll_announce(5).drop.is_some());
    h.handle_observation(&obs(6, kit.tile(9, 5), 4.0)).unwrap();
    h.handle_observation(&offered(obs(9, kit.tile(12, 5), 7.0), 8, kit.tile(12, 7)))
        .unwrap();
    let a = h.poll_announce(9).announcement.expect("announced");
    assert_eq!((a.task, a.cost, a.first_posted), (8, 4.0, 9));
}

#[test]
fn announces_every_tick_then_drops_after_exactly_patience_ticks() {
    let mut p = unit_params();
    p.hunter_patience = 4;
    let kit = Kit::new(p);
    let (tile, task_tile) = (kit.tile(3, 3), kit.tile(4, 3));
    let mut h = kit.holding_hunter(1, 10, tile, 6.0, 42, task_tile);
    for tick in 10..14 {
        if tick > 10 {
            h.handle_observation(&obs(tick, tile, 6.0)).unwrap();
        }
        let out = h.poll_announce(tick);
        let a = out.announcement.expect("announced while waiting");
        assert_eq!(
            a,
            Announcement {
                hunter: 1,
                task: 42,
                tile: task_tile,
                cost: 6.0,
                first_posted: 10
            }
        );
        assert_eq!(out.drop, None);
        assert!(h.poll_step(tick).tiles.is_empty(), "a holding hunter stays");
    }
    h.handle_observation(&obs(14, tile, 6.0)).unwrap();
    let out = h.poll_announce(14);
    assert_eq!(out.announcement, None);
    assert_eq!(
        out.drop,
        Some(Drop {
            hunter: 1,
            task: 42,
            reason: DropReason::Patience
        })
    );
    assert_eq!(h.held_task(), None);
    assert!(
        !h.poll_step(14).tiles.is_empty(),
        "a free hunter explores again"
    );
}

#[test]
fn drops_a_task_whose_cost_is_in_state_three() {
    let kit = Kit::new(unit_params()); // R_c = 10, R_u = 20
    let tile = kit.tile(0, 0);
    let mut h = kit.holding_hunter(0, 2, tile, 20.5, 5, tile);
    let out = h.poll_announce(2);
    assert_eq!(
        out.drop,
        Some(Drop {
            hunter: 0,
            task: 5,
            reason: DropReason::Unprofitable
        })
    );
    assert_eq!(out.announcement, None);
    assert_eq!(h.held_task(), None);
    // At c = R_u the hunter is in state 2 (interval [1, 1]) and keeps the task.
    let mut h = kit.holding_hunter(0, 2, tile, 20.0, 5, tile);
    let out = h.poll_announce(2);
    assert_eq!(out.drop, None);
    assert_eq!(out.announcement.map(|a| a.cost), Some(20.0));
}

#[test]
fn beta_zero_hunter_keeps_a_task_up_to_r_c_only() {
    let mut p = unit_params();
    p.hunter_margins = Margins {
        alpha: 1.0,
        beta: 0.0,
    }; // R_c = R_u = 10
    let kit = Kit::new(p);
    let tile = kit.tile(0, 0);
    let mut h = kit.holding_hunter(0, 0, tile, 10.0, 1, tile);
    assert!(h.poll_announce(0).announcement.is_some());
    let mut h = kit.holding_hunter(0, 0, tile, 10.5, 1, tile);
    assert_eq!(
        h.poll_announce(0).drop.map(|d| d.reason),
        Some(DropReason::Unprofitable)
    );
}

#[test]
fn holding_hunter_does_not_move_and_free_hunter_does() {
    let kit = Kit::new(unit_params());
    let mut free = kit.hunter(0);
    free.handle_observation(&obs(0, kit.tile(10, 10), 0.0))
        .unwrap();
    let _ = free.poll_announce(0);
    assert_eq!(free.poll_step(0).tiles.len(), 1);
    let mut held = kit.holding_hunter(0, 0, kit.tile(10, 10), 0.0, 3, kit.tile(11, 10));
    let _ = held.poll_announce(0);
    assert!(held.poll_step(0).tiles.is_empty());
}

#[test]
fn an_offer_while_holding_is_a_protocol_error_and_keeps_the_task() {
    let kit = Kit::new(unit_params());
    let tile = kit.tile(2, 2);
    let mut h = kit.holding_hunter(0, 0, tile, 1.0, 3, tile);
    let err = h
        .handle_observation(&offered(obs(1, tile, 1.0), 9, kit.tile(3, 2)))
        .unwrap_err();
    assert_eq!(err, ProtocolError::OfferWhileHolding { task: 9 });
    assert_eq!(h.held_task(), Some(3));
    let a = h.poll_announce(1).announcement.expect("still announced");
    assert_eq!((a.task, a.cost, a.first_posted), (3, 1.0, 0));
}

#[test]
fn readiness_for_a_task_not_held_is_a_protocol_error() {
    let kit = Kit::new(unit_params());
    let tile = kit.tile(2, 2);
    let mut free = kit.hunter(0);
    free.handle_observation(&obs(0, tile, 0.0)).unwrap();
    let r = Readiness {
        gatherer: 0,
        hunter: 0,
        task: 3,
    };
    assert_eq!(
        free.handle_readiness(&r),
        Err(ProtocolError::NotHolding { task: 3 })
    );
    let mut h = kit.holding_hunter(0, 0, tile, 1.0, 3, tile);
    let _ = h.poll_announce(0);
    let other_task = Readiness {
        gatherer: 0,
        hunter: 0,
        task: 4,
    };
    assert_eq!(
        h.handle_readiness(&other_task),
        Err(ProtocolError::NotHolding { task: 4 })
    );
    let other_hunter = Readiness {
        gatherer: 0,
        hunter: 1,
        task: 3,
    };
    assert_eq!(
        h.handle_readiness(&other_hunter),
        Err(ProtocolError::NotHolding { task: 3 })
    );
    // None of these started a negotiation.
    assert!(!h.begin_negotiation());
    assert_eq!(h.held_task(), Some(3));
}

#[test]
fn duplicate_readiness_from_one_gatherer_is_an_error_and_counts_once() {
    let kit = Kit::new(unit_params());
    let tile = kit.tile(2, 2);
    let mut h = kit.holding_hunter(0, 0, tile, 1.0, 3, tile);
    let _ = h.poll_announce(0);
    let r = Readiness {
        gatherer: 2,
        hunter: 0,
        task: 3,
    };
    assert_eq!(h.handle_readiness(&r), Ok(()));
    assert_eq!(
        h.handle_readiness(&r),
        Err(ProtocolError::Duplicate {
            from: AgentId::gatherer(2)
        })
    );
    assert!(h.begin_negotiation());
    // One participant: a bargain.
    let (g, req) = h.poll_request().expect("an offer");
    assert_eq!(g, 2);
    assert!(matches!(
        req,
        hgmp_model::messages::HunterRequest::Offer {
            task: 3,
            index: 0,
            ..
        }
    ));
    h.handle_response(2, GathererResponse::Accept).unwrap();
    let report = h.take_report().expect("finished");
    assert_eq!(report.participants, vec![2]);
}

#[test]
fn a_response_without_a_negotiation_is_a_protocol_error() {
    let kit = Kit::new(unit_params());
    let tile = kit.tile(2, 2);
    let mut h = kit.holding_hunter(0, 0, tile, 1.0, 3, tile);
    let _ = h.poll_announce(0);
    assert_eq!(
        h.handle_response(1, GathererResponse::Accept),
        Err(ProtocolError::Unexpected {
            from: AgentId::gatherer(1)
        })
    );
    assert_eq!(h.held_task(), Some(3));
}
