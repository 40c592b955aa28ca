//! The world's exclusive sensor (SPEC section 3): the nearest hidden task in a free hunter's
//! disc, ties to the lower task id, one hunter per task per tick in hunter order, no blacklisted
//! task after a drop. Checked against a reference over many seeded worlds.

use hgmp_model::messages::{AgentId, Drop, DropReason, Observation, Role};
use hgmp_model::params::{Params, StartPlacement};
use hgmp_model::world::{TaskState, World};
use std::collections::BTreeSet;

fn small(seed: u64, hunters: u32, tasks: u32, radius: f64) -> Params {
    let mut p = Params::paper();
    p.grid_width = 12;
    p.grid_height = 12;
    p.hunters = hunters;
    p.gatherers = 1;
    p.tasks = tasks;
    p.start = StartPlacement::Random;
    p.hunter_sensing_radius = radius;
    p.seed = seed;
    p
}

/// What the sensor should offer each hunter, in hunter order: the nearest hidden task at
/// Euclidean distance < radius (ties: lower id), not offered to a lower hunter this tick, not on
/// the hunter's blacklist; nothing to a hunter that holds a task.
fn reference(world: &World, holding: &[bool], blacklist: &[BTreeSet<u32>]) -> Vec<Option<u32>> {
    let grid = world.grid();
    let radius = world.params().hunter_sensing_radius;
    let mut taken = BTreeSet::new();
    (0..world.params().hunters)
        .map(|h| {
            if holding[h as usize] {
                return None;
            }
            let at = world.position(AgentId::hunter(h)).expect("a hunter");
            let best = world
                .tasks()
                .iter()
                .filter(|t| t.state == TaskState::Hidden && !taken.contains(&t.id))
                .filter(|t| {
                    !blacklist[h as usize].contains(&t.id) && grid.euclid(at, t.tile) < radius
                })
                .min_by(|a, b| {
                    grid.euclid(at, a.tile)
                        .total_cmp(&grid.euclid(at, b.tile))
                        .then(a.id.cmp(&b.id))
                })
                .map(|t| t.id);
            taken.extend(best);
            best
        })
        .collect()
}

fn hunter_offers(obs: &[(AgentId, Observation)]) -> Vec<Option<u32>> {
    obs.iter()
        .filter(|(id, _)| id.role == Role::Hunter)
        .map(|(_, o)| o.offered.map(|s| s.task))
        .collect()
}

#[test]
fn sensor_offers_the_nearest_hidden_task_exclusively_in_hunter_order() {
    let (mut ties, mut contested) = (0, 0);
    for seed in 0..150 {
        let mut w = World::new(&small(seed, 3, 8, 5.0)).unwrap();
        let none = vec![BTreeSet::new(); 3];
        let want = reference(&w, &[false; 3], &none);
        let obs = w.observe();
        let got = hunter_offers(&obs);
        assert_eq!(got, want, "seed {seed}");
        // Sightings name the task's true tile; offered tasks are held by their hunter.
        for (id, o) in &obs {
            if let Some(s) = o.offered {
                assert_eq!(w.tasks()[s.task as usize].tile, s.tile);
                assert_eq!(
                    w.tasks()[s.task as usize].state,
                    TaskState::Held { hunter: id.index }
                );
            }
        }
        w.check_invariant().unwrap();
        // How often the rules mattered: a tie at the nearest distance, or a task a higher
        // hunter would have got had a lower one not taken it first.
        let grid = w.grid().clone();
        for h in 0..3u32 {
            let at = w.position(AgentId::hunter(h)).unwrap();
            let mut d: Vec<f64> = w
                .tasks()
                .iter()
                .map(|t| grid.euclid(at, t.tile))
                .filter(|&d| d < 5.0)
                .collect();
            d.sort_by(f64::total_cmp);
            if d.len() >= 2 && d[0] == d[1] {
                ties += 1;
            }
            let alone = reference_alone(&w, h);
            if alone.is_some() && alone != got[h as usize] {
                contested += 1;
            }
        }
        // Next tick every hunter that took a task holds it and is offered nothing.
        w.end_tick();
        let holding: Vec<bool> = got.iter().map(Option::is_some).collect();
        let again = hunter_offers(&w.observe());
        for (h, o) in again.iter().enumerate() {
            if holding[h] {
                assert_eq!(*o, None, "seed {seed}: hunter {h} holds a task");
            }
        }
        assert_eq!(again, reference(&w, &holding, &none), "seed {seed}, tick 1");
        w.check_invariant().unwrap();
    }
    assert!(
        ties > 0 && contested > 0,
        "ties {ties}, contested {contested}: the seeds do not exercise the rules"
    );
}

/// The task hunter `h` would see at tick 0 with no other hunter (all tasks hidden).
fn reference_alone(w: &World, h: u32) -> Option<u32> {
    let grid = w.grid();
    let at = w.position(AgentId::hunter(h)).unwrap();
    w.tasks()
        .iter()
        .filter(|t| grid.euclid(at, t.tile) < w.params().hunter_sensing_radius)
        .min_by(|a, b| {
            grid.euclid(at, a.tile)
                .total_cmp(&grid.euclid(at, b.tile))
                .then(a.id.cmp(&b.id))
        })
        .map(|t| t.id)
}

#[test]
fn a_dropped_task_is_hidden_again_and_never_offered_again_to_that_hunter() {
    for seed in 0..10 {
        // Both hunters see the whole grid; each drops whatever it takes, every tick.
        let mut w = World::new(&small(seed, 2, 4, 20.0)).unwrap();
        let mut blacklist = vec![BTreeSet::new(); 2];
        let mut drops = 0;
        for tick in 0..10 {
            let want = reference(&w, &[false; 2], &blacklist);
            let got = hunter_offers(&w.observe());
            assert_eq!(got, want, "seed {seed}, tick {tick}");
            w.check_invariant().unwrap();
            for (h, task) in got.iter().enumerate() {
                let Some(task) = *task else { continue };
                assert!(!blacklist[h].contains(&task));
                w.handle_drop(&Drop {
                    hunter: h as u32,
                    task,
                    reason: DropReason::Patience,
                })
                .unwrap();
                assert_eq!(w.tasks()[task as usize].state, TaskState::Hidden);
                blacklist[h].insert(task);
                drops += 1;
                w.check_invariant().unwrap();
            }
            w.end_tick();
        }
        // Each hunter has dropped every task once; nothing is left to offer either.
        assert_eq!(
            blacklist,
            vec![(0..4).collect::<BTreeSet<u32>>(); 2],
            "seed {seed}"
        );
        assert_eq!(hunter_offers(&w.observe()), vec![None, None]);
        let m = w.report().mission;
        assert_eq!(
            (m.dropped_tasks, m.dropped_patience, m.dropped_unprofitable),
            (drops, drops, 0)
        );
        assert_eq!(drops, 8);
        assert_eq!(m.invalid_messages, 0);
    }
}
