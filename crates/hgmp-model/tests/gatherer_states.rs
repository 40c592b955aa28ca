//! The gatherer's states (SPEC section 6, Algorithm 2): ChoosePartner's order and its two skips,
//! the queue limit, cost models, plan ordering, motion along the plan, and protocol errors.

mod common;

use common::{Kit, close, obs, unit_params};
use hgmp_model::distance::Distances;
use hgmp_model::error::ProtocolError;
use hgmp_model::gatherer::Gatherer;
use hgmp_model::grid::{Grid, Tile};
use hgmp_model::messages::{Announcement, GathererResponse, HunterRequest, Readiness};
use hgmp_model::params::{Connectivity, CostModel, PlanOrdering};

fn ann(hunter: u32, task: u32, tile: Tile, first_posted: u32) -> Announcement {
    Announcement {
        hunter,
        task,
        tile,
        cost: 1.0,
        first_posted,
    }
}

/// Phases 3-4 of one tick for a gatherer that wins `a` at share `share` by bargaining.
fn agree(g: &mut Gatherer, a: Announcement, share: f64) {
    g.handle_board(&[a]);
    let r = g.poll_readiness().expect("readiness for the task");
    assert_eq!((r.hunter, r.task), (a.hunter, a.task));
    let offer = HunterRequest::Offer {
        task: a.task,
        share_gatherer: share,
        index: 0,
    };
    assert_eq!(
        g.handle_request(a.hunter, offer),
        Ok(GathererResponse::Accept)
    );
    g.end_negotiation();
}

/// The readiness a gatherer sends for this board.
fn choose(g: &mut Gatherer, board: &[Announcement]) -> Option<Readiness> {
    g.handle_board(board);
    g.poll_readiness()
}

/// The bid the gatherer would place for the candidate it chose on this board.
fn bid_for(g: &mut Gatherer, a: Announcement) -> Option<f64> {
    choose(g, &[a])?;
    match g.handle_request(a.hunter, HunterRequest::BidRequest { task: a.task }) {
        Ok(GathererResponse::Bid(b)) => Some(b),
        other => panic!("not a bid: {other:?}"),
    }
}

#[test]
fn choose_partner_tries_the_oldest_announcement_first_ties_to_lower_hunter() {
    let kit = Kit::new(unit_params());
    let mut g = kit.gatherer_at(0, 6, kit.tile(10, 10));
    let near = |x| kit.tile(x, 10);
    // Handed over in hunter order; hunters 1 and 2 are the oldest (tick 3).
    let board = [
        ann(0, 10, near(11), 5),
        ann(1, 11, near(12), 3),
        ann(2, 12, near(13), 3),
    ];
    assert_eq!(
        choose(&mut g, &board),
        Some(Readiness {
            gatherer: 0,
            hunter: 1,
            task: 11
        })
    );
    // The board's own order does not matter.
    let shuffled = [board[2], board[0], board[1]];
    assert_eq!(choose(&mut g, &shuffled).map(|r| r.hunter), Some(1));
    // At most one readiness per tick.
    assert_eq!(g.poll_readiness(), None);
}

#[test]
fn step_two_skips_a_candidate_in_state_three() {
    let kit = Kit::new(unit_params()); // R_c = 10, R_u = 20
    let mut g = kit.gatherer_at(0, 6, kit.tile(0, 0));
    // The oldest task is at distance 21 (state 3), the next at 15 (state 2).
    let board = [
        ann(0, 10, kit.tile(19, 2), 1),
        ann(1, 11, kit.tile(15, 0), 2),
        ann(2, 12, kit.tile(1, 0), 3),
    ];
    assert_eq!(choose(&mut g, &board).map(|r| r.task), Some(11));
    // Nothing left but state-3 candidates: no readiness.
    assert_eq!(choose(&mut g, &board[..1]), None);
    // Exactly R_u is state 2, not skipped.
    assert_eq!(
        choose(&mut g, &[ann(0, 13, kit.tile(19, 1), 1)]).map(|r| r.task),
        Some(13)
    );
}

#[test]
fn step_three_skips_a_candidate_that_breaks_an_agreed_task() {
    let kit = Kit::new(unit_params());
    // Plan: A at distance 9 (cost 9). Candidate B at distance 2 on the other side goes first in
    // Gamma' and stretches A's leg to 11 > R_c: A fails (6) with share 0, not with share 0.5.
    let a = ann(0, 20, kit.tile(10, 1), 0);
    let b = ann(1, 21, kit.tile(10, 12), 1);
    let c = ann(2, 22, kit.tile(10, 3), 2); // on the way to A: harmless
    for (share, expect_b) in [(0.0, false), (0.5, true)] {
        let mut g = kit.gatherer_at(0, 0, kit.tile(10, 10));
        agree(&mut g, a, share);
        g.handle_observation(&obs(1, kit.tile(10, 10), 0.0));
        let got = choose(&mut g, &[b, c]).map(|r| r.task);
        assert_eq!(got, Some(if expect_b { 21 } else { 22 }), "share {share}");
    }
}

#[test]
fn a_full_plan_sends_no_readiness() {
    let mut p = unit_params();
    p.gatherer_queue = 1;
    let kit = Kit::new(p.clone());
    let mut g = kit.gatherer_at(0, 0, kit.tile(10, 10));
    agree(&mut g, ann(0, 1, kit.tile(10, 12), 0), 0.5);
    g.handle_observation(&obs(1, kit.tile(10, 10), 0.0));
    assert_eq!(choose(&mut g, &[ann(1, 2, kit.tile(10, 8), 1)]), None);
    // With room for two, the same board gets a readiness.
    p.gatherer_queue = 2;
    let kit = Kit::new(p);
    let mut g = kit.gatherer_at(0, 0, kit.tile(10, 10));
    agree(&mut g, ann(0, 1, kit.tile(10, 12), 0), 0.5);
    g.handle_observation(&obs(1, kit.tile(10, 10), 0.0));
    assert_eq!(
        choose(&mut g, &[ann(1, 2, kit.tile(10, 8), 1)]).map(|r| r.task),
        Some(2)
    );
}

fn cost_model(model: CostModel) -> Kit {
    let mut p = unit_params();
    p.gatherer_cost_model = model;
    Kit::new(p)
}

#[test]
fn leg_and_cumulative_cost_models_price_a_second_task_differently() {
    // Plan: A at distance 6. Candidate B 6 beyond A: its leg is 6, its cumulative cost 12.
    for (model, bid) in [(CostModel::Leg, 1.0), (CostModel::Cumulative, 0.8)] {
        let kit = cost_model(model);
        let mut g = kit.gatherer_at(0, 0, kit.tile(2, 5));
        agree(&mut g, ann(0, 1, kit.tile(8, 5), 0), 0.0);
        g.handle_observation(&obs(1, kit.tile(2, 5), 0.0));
        let b = bid_for(&mut g, ann(1, 2, kit.tile(14, 5), 1)).expect("readiness");
        assert!(close(b, bid), "{model:?}: bid {b}");
        assert_eq!(g.plan().len(), 1, "a bid alone does not change the plan");
    }
    // B 15 beyond A: leg 15 is state 2, cumulative 21 is state 3.
    for (model, ready) in [(CostModel::Leg, true), (CostModel::Cumulative, false)] {
        let kit = cost_model(model);
        let mut g = kit.gatherer_at(0, 0, kit.tile(0, 5));
        agree(&mut g, ann(0, 1, kit.tile(6, 5), 0), 0.0);
        g.handle_observation(&obs(1, kit.tile(0, 5), 0.0));
        let got = choose(&mut g, &[ann(1, 2, kit.tile(19, 3), 1)]);
        assert_eq!(got.is_some(), ready, "{model:?}");
    }
}

#[test]
fn leg_cost_of_the_first_task_includes_the_distance_since_the_last_gather() {
    // Distance 6 to the task after 5 moved since the last gather: leg cost 11 (bid 0.9); the
    // cumulative cost counts from the agreement only (6, bid 1).
    for (model, bid) in [(CostModel::Leg, 0.9), (CostModel::Cumulative, 1.0)] {
        let kit = cost_model(model);
        let mut g = kit.gatherer(0);
        let mut o = obs(3, kit.tile(4, 4), 9.0);
        o.since_gather = 5.0;
        g.handle_observation(&o);
        let b = bid_for(&mut g, ann(0, 1, kit.tile(10, 4), 0)).expect("readiness");
        assert!(close(b, bid), "{model:?}: bid {b}");
    }
}

#[test]
fn cumulative_cost_counts_the_distance_moved_since_the_agreement() {
    // A agreed at odometer 0, 9 away on row 0, share 0 (cost 9 <= R_c). After 3 steps toward
    // it, candidate C one tile off the path goes first in Gamma' and leaves 8 to walk to A.
    // Cumulative: A costs 3 + 8 = 11 > R_c and C is skipped (step 3). Leg: A's leg is 7 and C
    // (3 since the last gather + 1) passes.
    for (model, ready) in [(CostModel::Leg, true), (CostModel::Cumulative, false)] {
        let kit = cost_model(model);
        let mut g = kit.gatherer_at(0, 0, kit.tile(0, 0));
        agree(&mut g, ann(0, 1, kit.tile(9, 0), 0), 0.0);
        let mut o = obs(3, kit.tile(3, 0), 3.0);
        o.since_gather = 3.0;
        g.handle_observation(&o);
        let got = choose(&mut g, &[ann(1, 2, kit.tile(3, 1), 3)]);
        assert_eq!(got.is_some(), ready, "{model:?}");
    }
    // A new candidate's cumulative cost starts at its agreement: 6 to A then 8 beyond is 14
    // (bid 0.6), whatever was moved before.
    let kit = cost_model(CostModel::Cumulative);
    let mut g = kit.gatherer_at(0, 0, kit.tile(0, 0));
    agree(&mut g, ann(0, 1, kit.tile(9, 0), 0), 1.0);
    g.handle_observation(&obs(3, kit.tile(3, 0), 3.0));
    let b = bid_for(&mut g, ann(1, 2, kit.tile(17, 0), 3)).expect("readiness");
    assert!(close(b, 0.6), "bid {b}");
}

#[test]
fn optimal_and_greedy_orderings_differ() {
    // On row 0, from x = 10, tasks agreed in this order: x = 12, x = 6, x = 19. Greedy walks
    // 12, 6, 19 (2 + 6 + 13 = 21); the optimal open path is 6, 12, 19 (4 + 6 + 7 = 17).
    for (ordering, xs) in [
        (PlanOrdering::Greedy, [12, 6, 19]),
        (PlanOrdering::Optimal, [6, 12, 19]),
    ] {
        let mut p = unit_params();
        p.reward_gather = 100.0; // R_c = 100: every leg is profitable whatever the share
        p.gatherer_ordering = ordering;
        let kit = Kit::new(p);
        let mut g = kit.gatherer_at(0, 0, kit.tile(10, 0));
        for (k, x) in [12, 6, 19].into_iter().enumerate() {
            g.handle_observation(&obs(k as u32, kit.tile(10, 0), 0.0));
            agree(
                &mut g,
                ann(k as u32, k as u32, kit.tile(x, 0), k as u32),
                0.5,
            );
        }
        let got: Vec<u32> = g.plan().iter().map(|e| kit.grid.xy(e.tile).0).collect();
        assert_eq!(got, xs, "{ordering:?}");
    }
}

/// Walk the gatherer along its plan, one observation per tick, until the plan is empty; every
/// step must be one legal step. Returns the number of steps taken to each task, in order.
fn walk(kit: &Kit, g: &mut Gatherer, mut tick: u32) -> Vec<(u32, u32)> {
    let mut at = g.tile();
    let (mut odometer, mut since, mut steps) = (0.0, 0.0, 0);
    let mut reached = Vec::new();
    let mut gathered = Vec::new();
    while !g.plan().is_empty() {
        let step = g.poll_step();
        assert_eq!(step.tiles.len(), 1, "speed 1, a plan to follow");
        let next = step.tiles[0];
        assert_eq!(
            kit.grid.step_cost(at, next),
            Some(1.0),
            "a legal step {at} -> {next}"
        );
        at = next;
        odometer += 1.0;
        since += 1.0;
        steps += 1;
        tick += 1;
        // What the world would report: a task of the plan on this tile is gathered.
        for e in g.plan() {
            if e.tile == at {
                gathered.push(e.task);
                reached.push((e.task, steps));
                since = 0.0;
            }
        }
        let mut o = obs(tick, at, odometer);
        o.since_gather = since;
        o.gathered = std::mem::take(&mut gathered);
        g.handle_observation(&o);
        assert!(steps < 1000, "the gatherer never arrives");
    }
    assert!(g.poll_step().tiles.is_empty(), "an idle gatherer stays");
    reached
}

#[test]
fn steps_follow_the_plan_and_reach_each_task_in_path_distance() {
    // A wall at x = 10 for y < 15: the way from the left half to the right goes around it.
    let mut p = unit_params();
    p.reward_gather = 100.0;
    let blocked = (0..400).map(|t| t % 20 == 10 && t / 20 < 15).collect();
    let kit = Kit::with_grid(p, Grid::new(20, 20, blocked, Connectivity::Four));
    let start = kit.tile(5, 5);
    let (a, b) = (kit.tile(15, 5), kit.tile(15, 2));
    let mut g = kit.gatherer_at(0, 0, start);
    agree(&mut g, ann(0, 1, a, 0), 0.5);
    g.handle_observation(&obs(1, start, 0.0));
    agree(&mut g, ann(1, 2, b, 1), 0.5);
    assert_eq!(
        g.plan().iter().map(|e| e.task).collect::<Vec<_>>(),
        vec![1, 2]
    );
    let mut d = Distances::new(&kit.grid);
    let (to_a, a_to_b) = (d.between(&kit.grid, start, a), d.between(&kit.grid, a, b));
    assert_eq!((to_a, a_to_b), (30.0, 3.0));
    let reached = walk(&kit, &mut g, 1);
    assert_eq!(reached, vec![(1, 30), (2, 33)]);
}

#[test]
fn requests_that_do_not_fit_the_state_are_protocol_errors() {
    let kit = Kit::new(unit_params());
    let task_tile = kit.tile(12, 10);
    let offer = |task, share| HunterRequest::Offer {
        task,
        share_gatherer: share,
        index: 0,
    };
    let wrong = |from, got| Err(ProtocolError::WrongRequest { from, got });

    // No readiness sent: nothing is expected.
    let mut g = kit.gatherer_at(0, 0, kit.tile(10, 10));
    assert_eq!(g.handle_request(0, offer(7, 0.5)), wrong(0, offer(7, 0.5)));

    // Readiness for hunter 0's task 7.
    assert!(choose(&mut g, &[ann(0, 7, task_tile, 0)]).is_some());
    let award = HunterRequest::Award {
        task: 7,
        share_gatherer: 0.5,
    };
    assert_eq!(
        g.handle_request(0, award),
        wrong(0, award),
        "an award without a bid"
    );
    let regret = HunterRequest::Regret { task: 7 };
    assert_eq!(
        g.handle_request(0, regret),
        wrong(0, regret),
        "a regret without a bid"
    );
    assert_eq!(
        g.handle_request(0, offer(8, 0.5)),
        wrong(0, offer(8, 0.5)),
        "another task"
    );
    assert_eq!(
        g.handle_request(1, offer(7, 0.5)),
        wrong(1, offer(7, 0.5)),
        "another hunter"
    );
    assert_eq!(
        g.handle_request(0, offer(7, f64::NAN))
            .map_err(|e| matches!(e, ProtocolError::BadShare { .. })),
        Err(true)
    );
    // The errors left the state alone: the right offer is still accepted, once.
    assert_eq!(
        g.handle_request(0, offer(7, 0.5)),
        Ok(GathererResponse::Accept)
    );
    assert_eq!(
        g.handle_request(0, offer(7, 0.5)),
        wrong(0, offer(7, 0.5)),
        "after the agreement"
    );
    assert_eq!(g.plan().len(), 1);

    // After a bid: only an award or a regret for that task fits.
    let mut g = kit.gatherer_at(0, 0, kit.tile(10, 10));
    assert!(bid_for(&mut g, ann(2, 9, task_tile, 0)).is_some());
    assert_eq!(g.handle_request(2, offer(9, 0.5)), wrong(2, offer(9, 0.5)));
    let bid_again = HunterRequest::BidRequest { task: 9 };
    assert_eq!(g.handle_request(2, bid_again), wrong(2, bid_again));
    let bad = HunterRequest::Award {
        task: 9,
        share_gatherer: 1.5,
    };
    assert_eq!(
        g.handle_request(2, bad),
        Err(ProtocolError::BadShare {
            what: "award",
            value: 1.5
        })
    );
    let other = HunterRequest::Award {
        task: 8,
        share_gatherer: 0.5,
    };
    assert_eq!(g.handle_request(2, other), wrong(2, other));
    assert!(g.plan().is_empty());
    let award = HunterRequest::Award {
        task: 9,
        share_gatherer: 0.25,
    };
    assert_eq!(g.handle_request(2, award), Ok(GathererResponse::Ack));
    assert_eq!(
        g.plan()
            .iter()
            .map(|e| (e.task, e.share))
            .collect::<Vec<_>>(),
        vec![(9, 0.25)]
    );
}

#[test]
fn a_negotiation_is_forgotten_at_the_end_of_phase_four() {
    let kit = Kit::new(unit_params());
    let mut g = kit.gatherer_at(0, 0, kit.tile(10, 10));
    assert!(choose(&mut g, &[ann(0, 7, kit.tile(12, 10), 0)]).is_some());
    g.end_negotiation();
    let offer = HunterRequest::Offer {
        task: 7,
        share_gatherer: 0.5,
        index: 0,
    };
    assert_eq!(
        g.handle_request(0, offer),
        Err(ProtocolError::WrongRequest {
            from: 0,
            got: offer
        })
    );
    assert!(g.plan().is_empty());
}
