//! The world refuses what does not fit its state (SPEC section 2): illegal steps and forged
//! drops, announcements and agreements are refused, counted in `invalid_messages`, and change
//! no task.

mod common;

use hgmp_model::distance::Distances;
use hgmp_model::error::ProtocolError;
use hgmp_model::grid::Tile;
use hgmp_model::messages::{
    AgentId, Agreement, Announcement, Drop, DropReason, NegotiationKind, NegotiationReport, Step,
};
use hgmp_model::params::{Obstacles, Params};
use hgmp_model::world::{TaskState, World};

fn small(seed: u64) -> Params {
    common::small_world(seed)
}

fn invalid(w: &World) -> u32 {
    w.report().mission.invalid_messages
}

fn step(tiles: &[Tile]) -> Step {
    Step::through(tiles.to_vec())
}

#[test]
fn illegal_steps_are_refused_and_counted() {
    // A wall at x = 6 for 2 <= y < 10, passable round both ends.
    let mut p = small(5);
    p.hunter_sensing_radius = 1.0;
    let blocked = (0..144u32)
        .map(|t| t % 12 == 6 && (2..10).contains(&(t / 12)))
        .collect();
    p.obstacles = Obstacles::Map {
        name: "wall".into(),
        blocked,
    };
    let mut w = World::new(&p).unwrap();
    let grid = w.grid().clone();
    assert!(!grid.is_free(grid.tile(6, 5)));
    let g = AgentId::gatherer(0);
    let at = |w: &World| w.position(g).unwrap();
    let odometer = |w: &World| w.report().agent(g).unwrap().distance;
    w.observe();

    // Not adjacent: two tiles away.
    let before = at(&w);
    let (x, y) = grid.xy(at(&w));
    let far = if x >= 2 {
        grid.tile(x - 2, y)
    } else {
        grid.tile(x + 2, y)
    };
    assert_eq!(
        w.handle_step(g, &step(&[far])),
        Err(ProtocolError::IllegalStep {
            agent: g,
            from: before,
            to: far
        })
    );
    assert_eq!((at(&w), odometer(&w), invalid(&w)), (before, 0.0, 1));
    // One step message per tick: a second one is refused too.
    assert_eq!(
        w.handle_step(g, &step(&[])),
        Err(ProtocolError::Duplicate { from: g })
    );
    assert_eq!(invalid(&w), 2);
    next_tick(&mut w);
    // Staying put is not a step either.
    assert!(w.handle_step(g, &step(&[before])).is_err());
    assert_eq!(invalid(&w), 3);
    next_tick(&mut w);

    // Beyond the speed (1): the first step is taken, the second refused.
    let mut d = Distances::new(&grid);
    let target = grid.tile(5, 5); // next to the wall
    let first = d
        .step_toward(&grid, before, target)
        .unwrap_or_else(|| grid.neighbors(before).as_slice()[0].0);
    let second = grid.neighbors(first).as_slice()[0].0;
    assert!(w.handle_step(g, &step(&[first, second])).is_err());
    assert_eq!((at(&w), odometer(&w), invalid(&w)), (first, 1.0, 4));
    w.end_tick();

    // Blocked: walk next to the wall, then into it.
    while at(&w) != target {
        w.observe();
        let next = d.step_toward(&grid, at(&w), target).unwrap();
        w.handle_step(g, &step(&[next])).unwrap();
        w.end_tick();
    }
    let walked = odometer(&w);
    w.observe();
    assert!(w.handle_step(g, &step(&[grid.tile(6, 5)])).is_err());
    assert_eq!((at(&w), odometer(&w), invalid(&w)), (target, walked, 5));
    next_tick(&mut w);
    // A legal step is accepted and not counted.
    w.handle_step(g, &step(&[grid.tile(5, 4)])).unwrap();
    assert_eq!(invalid(&w), 5);
    // An agent that is not in the mission.
    assert!(w.handle_step(AgentId::gatherer(9), &step(&[])).is_err());
    assert_eq!(invalid(&w), 6);
    w.check_invariant().unwrap();
}

#[test]
fn a_holding_hunter_may_not_move() {
    let mut w = World::new(&small(1)).unwrap();
    let obs = w.observe();
    assert!(obs[0].1.offered.is_some());
    let h = AgentId::hunter(0);
    let at = w.position(h).unwrap();
    let next = w.grid().neighbors(at).as_slice()[0].0;
    assert!(w.handle_step(h, &step(&[next])).is_err());
    assert_eq!((w.position(h), invalid(&w)), (Some(at), 1));
    // Standing still is fine.
    next_tick(&mut w);
    w.handle_step(h, &Step::default()).unwrap();
    assert_eq!(invalid(&w), 1);
}

fn report(hunter: u32, task: u32, agreement: Option<Agreement>) -> NegotiationReport {
    NegotiationReport {
        hunter,
        task,
        kind: NegotiationKind::Bargain,
        participants: vec![0],
        offers_sent: 1,
        offers_rejected: 0,
        agreement,
    }
}

fn deal(task: u32, gatherer: u32, share_hunter: f64, share_gatherer: f64) -> Option<Agreement> {
    Some(Agreement {
        hunter: 0,
        gatherer,
        task,
        share_hunter,
        share_gatherer,
        kind: NegotiationKind::Bargain,
    })
}

#[test]
fn forged_messages_are_refused_counted_and_change_no_task() {
    let mut w = World::new(&small(2)).unwrap();
    let obs = w.observe();
    let a = obs[0].1.offered.expect("hunter 0 holds a task").task;
    let b = obs[1].1.offered.expect("hunter 1 holds a task").task;
    let hidden = w
        .tasks()
        .iter()
        .find(|t| t.state == TaskState::Hidden)
        .expect("a hidden task")
        .id;
    let a_tile = w.tasks()[a as usize].tile;
    let before = w.tasks().to_vec();

    let drops = [
        Drop {
            hunter: 0,
            task: b,
            reason: DropReason::Patience,
        }, // held by hunter 1
        Drop {
            hunter: 0,
            task: hidden,
            reason: DropReason::Patience,
        }, // held by nobody
        Drop {
            hunter: 7,
            task: a,
            reason: DropReason::Unprofitable,
        }, // no such hunter
    ];
    for d in &drops {
        assert!(w.handle_drop(d).is_err(), "{d:?}");
    }
    let announcements = [
        Announcement {
            hunter: 0,
            task: b,
            tile: w.tasks()[b as usize].tile,
            cost: 1.0,
            first_posted: 0,
        },
        Announcement {
            hunter: 0,
            task: a,
            tile: a_tile + 1,
            cost: 1.0,
            first_posted: 0,
        },
        Announcement {
            hunter: 9,
            task: a,
            tile: a_tile,
            cost: 1.0,
            first_posted: 0,
        },
    ];
    for an in &announcements {
        assert!(w.handle_announcement(an).is_err(), "{an:?}");
    }
    let reports = [
        report(0, b, deal(b, 0, 0.5, 0.5)), // a task hunter 0 does not hold
        report(0, a, deal(a, 9, 0.5, 0.5)), // an unknown gatherer
        report(0, a, deal(a, 0, 1.5, -0.5)), // shares outside [0, 1]
        report(0, a, deal(a, 0, f64::NAN, 0.5)), // not a number
        report(0, a, deal(a, 1, 0.5, 0.5)), // gatherer 1 did not take part
        report(0, a, deal(hidden, 0, 0.5, 0.5)), // the agreement names another task
        report(9, a, None),                 // no such hunter
    ];
    for r in &reports {
        assert!(w.handle_report(r).is_err(), "{r:?}");
    }
    assert!(matches!(
        w.handle_report(&reports[1]),
        Err(ProtocolError::UnknownAgent { .. })
    ));
    assert!(matches!(
        w.handle_report(&reports[2]),
        Err(ProtocolError::BadShare { .. })
    ));
    let refused = (drops.len() + announcements.len() + reports.len() + 2) as u32;
    assert_eq!(invalid(&w), refused);
    assert_eq!(w.tasks(), &before[..], "no task changed state");
    assert!(w.board().is_empty());
    let m = w.report().mission;
    assert_eq!((m.agreements, m.bargains, m.dropped_tasks), (0, 0, 0));
    w.check_invariant().unwrap();

    // The honest versions are accepted.
    let honest = Announcement {
        hunter: 0,
        task: a,
        tile: a_tile,
        cost: 1.0,
        first_posted: 0,
    };
    w.handle_announcement(&honest).unwrap();
    assert_eq!(w.board(), &[honest]);
    w.handle_report(&report(0, a, deal(a, 0, 0.5, 0.5)))
        .unwrap();
    assert_eq!(
        w.tasks()[a as usize].state,
        TaskState::Assigned {
            agent: AgentId::gatherer(0)
        }
    );
    w.handle_drop(&Drop {
        hunter: 1,
        task: b,
        reason: DropReason::Patience,
    })
    .unwrap();
    assert_eq!(w.tasks()[b as usize].state, TaskState::Hidden);
    assert_eq!(invalid(&w), refused);
    // A drop of the task just agreed is now stale.
    assert!(
        w.handle_drop(&Drop {
            hunter: 0,
            task: a,
            reason: DropReason::Patience
        })
        .is_err()
    );
    assert_eq!(invalid(&w), refused + 1);
    w.check_invariant().unwrap();
}

#[test]
fn an_agreement_whose_shares_do_not_sum_to_one_is_refused() {
    let mut w = World::new(&small(2)).unwrap();
    let a = w.observe()[0]
        .1
        .offered
        .expect("hunter 0 holds a task")
        .task;
    let before = w.tasks().to_vec();
    assert!(
        w.handle_report(&report(0, a, deal(a, 0, 0.7, 0.7)))
            .is_err()
    );
    assert!(
        w.handle_report(&report(0, a, deal(a, 0, 0.2, 0.3)))
            .is_err()
    );
    assert_eq!(invalid(&w), 2);
    assert_eq!(w.tasks(), &before[..]);
}

/// Close the tick and open the next one (one step message per agent per tick).
fn next_tick(w: &mut World) {
    w.end_tick();
    w.observe();
}
