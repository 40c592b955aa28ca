//! The baselines on small cases computed by hand: who wins an SSI round, the CBBA consensus of
//! two gatherers over three tasks, greedy's choice. (The central planner's 3 x 3 assignment is
//! a unit test of `mission/world/planner.rs`.)

use hgmp_model::allocator::{GathererAllocator, Setup, Turn};
use hgmp_model::cbba::Cbba;
use hgmp_model::greedy::Greedy;
use hgmp_model::hunter::ssi_winner;
use hgmp_model::messages::{Announcement, PeerMessage};

/// Points on a line: the gatherer at `at`, tasks 1, 2, 3 at `tasks` (no plan).
fn turn(
    tick: u32,
    gatherer: u32,
    at: f64,
    tasks: &[(u32, f64)],
    messages: Vec<PeerMessage>,
) -> Turn {
    let xs: Vec<f64> = std::iter::once(at)
        .chain(tasks.iter().map(|t| t.1))
        .collect();
    let n = xs.len();
    let distances = (0..n * n).map(|k| (xs[k / n] - xs[k % n]).abs()).collect();
    Turn {
        tick,
        gatherer,
        gatherers: 2,
        width: 100,
        tile: 0,
        room: 3,
        plan: Vec::new(),
        board: tasks
            .iter()
            .map(|&(task, _)| Announcement {
                hunter: task,
                task,
                tile: task,
                cost: 5.0,
                first_posted: 0,
            })
            .collect(),
        messages,
        settled: Vec::new(),
        distances,
    }
}

#[test]
fn the_lowest_marginal_cost_wins_an_ssi_round() {
    // Three bidders' marginal costs; gatherer 2 adds the fewest tiles.
    assert_eq!(
        ssi_winner(&[0, 1, 2], &[Some(7.0), Some(4.0), Some(3.0)]),
        Some(2)
    );
    // A tie goes to the lower gatherer; a missing bid does not take part; one bid suffices.
    assert_eq!(
        ssi_winner(&[0, 1, 2], &[Some(4.0), None, Some(4.0)]),
        Some(0)
    );
    assert_eq!(ssi_winner(&[3], &[Some(9.5)]), Some(3));
    assert_eq!(ssi_winner(&[0, 1], &[None, None]), None);
}

#[test]
fn greedy_claims_the_task_nearest_to_the_end_of_its_plan() {
    let t = turn(0, 0, 0.0, &[(1, 6.0), (2, 2.0), (3, -2.0)], Vec::new());
    // Tasks 2 and 3 are both 2 tiles away: the lower id wins.
    assert_eq!(Greedy.decide(&t).claim.unwrap().task, 2);
    let mut full = t.clone();
    full.room = 0;
    assert!(Greedy.decide(&full).claim.is_none());
}

/// Gatherer 0 at x = 0, gatherer 1 at x = 10; tasks 1, 2, 3 at x = 2, 6, 9. By hand:
/// tick 0, each alone: g0 adds 1 (-2), 2 (-4), 3 (-3); g1 adds 3 (-1), 2 (-3), 1 (-4).
/// tick 1, after each other's message: task 1 is g0's (-2 > -4), tasks 2 and 3 are g1's
/// (-3 > -4, -1 > -3); g0 keeps [1] and claims it, g1 keeps [3, 2] and claims 3.
/// tick 2: g1 claims 2. Every task has one winner, the same for both.
#[test]
fn cbba_two_gatherers_agree_on_three_tasks() {
    let tasks = [(1, 2.0), (2, 6.0), (3, 9.0)];
    let setup = |g| Setup {
        gatherer: g,
        gatherers: 2,
        hunters: 3,
        queue: 3,
        seed: 0,
    };
    let (mut a, mut b) = (Cbba::new(&setup(0)), Cbba::new(&setup(1)));
    let da = a.decide(&turn(0, 0, 0.0, &tasks, Vec::new()));
    let db = b.decide(&turn(0, 1, 10.0, &tasks, Vec::new()));
    assert!(
        da.claim.is_none() && db.claim.is_none(),
        "nothing claimed before a round"
    );
    assert_eq!(a.bundle(), vec![1, 2, 3]);
    assert_eq!(b.bundle(), vec![3, 2, 1]);
    let da1 = a.decide(&turn(1, 0, 0.0, &tasks, db.messages.clone()));
    let db1 = b.decide(&turn(1, 1, 10.0, &tasks, da.messages.clone()));
    assert_eq!(da1.claim.unwrap().task, 1);
    assert_eq!(db1.claim.unwrap().task, 3);
    assert_eq!(a.bundle(), Vec::<u32>::new());
    assert_eq!(b.bundle(), vec![2]);
    for (task, winner) in [(1, 0), (2, 1), (3, 1)] {
        assert_eq!(
            a.win(task).unwrap().winner,
            Some(winner),
            "g0 on task {task}"
        );
        assert_eq!(
            b.win(task).unwrap().winner,
            Some(winner),
            "g1 on task {task}"
        );
    }
    // Task 1 and 3 are booked and leave the board; g1 claims task 2 in the next round.
    let left = [(2, 6.0)];
    let db2 = b.decide(&turn(2, 1, 10.0, &left, da1.messages.clone()));
    assert_eq!(db2.claim.unwrap().task, 2);
    let da2 = a.decide(&turn(2, 0, 2.0, &left, db1.messages.clone()));
    assert!(da2.claim.is_none(), "g0 never wins task 2");
}
