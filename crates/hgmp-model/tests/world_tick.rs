//! The world through whole ticks: an agreement assigns a task, a gatherer on its task's tile
//! gathers it, a new task respawns (perpetual), and the task invariant holds after every phase.

mod common;

use common::{Phase, Team};
use hgmp_model::distance::Distances;
use hgmp_model::grid::Tile;
use hgmp_model::known_map::Disc;
use hgmp_model::messages::{AgentId, Agreement, NegotiationKind, NegotiationReport, Role, Step};
use hgmp_model::params::{Params, StartPlacement};
use hgmp_model::world::{TaskState, World};
use std::collections::BTreeSet;

fn small(seed: u64, radius: f64) -> Params {
    let mut p = Params::paper();
    p.grid_width = 12;
    p.grid_height = 12;
    p.hunters = 1;
    p.gatherers = 1;
    p.tasks = 4;
    p.start = StartPlacement::Random;
    p.hunter_sensing_radius = radius;
    p.seed = seed;
    p
}

/// Tiles sensed so far, as the world marks them in phase 1 (every agent's disc).
fn sense(world: &World, known: &mut BTreeSet<Tile>) {
    for id in world.agents() {
        let r = match id.role {
            Role::Hunter => world.params().hunter_sensing_radius,
            _ => world.params().gatherer_sensing_radius,
        };
        let at = world.position(id).unwrap();
        known.extend(Disc::new(r).tiles(world.grid(), at));
    }
}

/// The world of the first seed on whose tick 0 hunter 0 is offered a task: the task, and the
/// tiles sensed so far.
fn world_with_a_held_task(radius: f64) -> (World, u32, BTreeSet<Tile>) {
    for seed in 0..1000 {
        let mut w = World::new(&small(seed, radius)).unwrap();
        let obs = w.observe();
        if let Some(s) = obs[0].1.offered {
            let mut known = BTreeSet::new();
            sense(&w, &mut known);
            return (w, s.task, known);
        }
    }
    panic!("no seed gives hunter 0 a task");
}

fn agreement(task: u32, share_gatherer: f64) -> NegotiationReport {
    NegotiationReport {
        hunter: 0,
        task,
        kind: NegotiationKind::Bargain,
        participants: vec![0],
        offers_sent: 1,
        offers_rejected: 0,
        agreement: Some(Agreement {
            hunter: 0,
            gatherer: 0,
            task,
            share_hunter: 1.0 - share_gatherer,
            share_gatherer,
            kind: NegotiationKind::Bargain,
        }),
    }
}

/// Agree hunter 0's task to gatherer 0 and walk the gatherer there; returns the world after the
/// respawn, the gathered task, and the tiles known when the new one spawned.
fn assign_and_gather(radius: f64) -> (World, u32, BTreeSet<Tile>) {
    let (mut w, task, mut known) = world_with_a_held_task(radius);
    let g = AgentId::gatherer(0);
    w.handle_report(&agreement(task, 0.25)).unwrap();
    assert_eq!(
        w.tasks()[task as usize].state,
        TaskState::Assigned { agent: g }
    );
    assert_eq!(w.tasks()[task as usize].share_gatherer, 0.25);
    w.check_invariant().unwrap();
    let goal = w.tasks()[task as usize].tile;
    let mut d = Distances::new(w.grid());
    let path = d.between(w.grid(), w.position(g).unwrap(), goal);
    let grid = w.grid().clone();
    let mut walked = 0.0;
    loop {
        let at = w.position(g).unwrap();
        let step = Step::through(d.step_toward(&grid, at, goal).into_iter().collect());
        walked += step.tiles.len() as f64;
        w.handle_step(g, &step).unwrap();
        w.check_invariant().unwrap();
        let done = w.tasks()[task as usize].state == TaskState::Gathered;
        assert_eq!(
            done,
            w.position(g) == Some(goal),
            "gathered exactly on arrival"
        );
        let spawned = w.tasks().len();
        w.end_tick();
        w.check_invariant().unwrap();
        if done {
            assert_eq!(walked, path);
            assert_eq!(w.tasks().len(), spawned + 1, "one task respawned");
            break;
        }
        assert_eq!(w.tasks().len(), spawned);
        w.observe();
        sense(&w, &mut known);
    }
    let m = w.report();
    assert_eq!(
        (m.mission.gathered, m.mission.gamma_t, m.mission.agreements),
        (1, 1, 1)
    );
    let book = m.agent(g).unwrap();
    assert_eq!((book.tasks, book.cost, book.distance), (1, path, path));
    let p = w.params();
    assert_eq!(book.incentive, p.reward_gather + 0.25 * p.reward_extra);
    (w, task, known)
}

fn check_spawn(w: &World, gathered: u32) -> Tile {
    let new = w.tasks().last().unwrap();
    assert_eq!(new.id as usize, w.tasks().len() - 1);
    assert_eq!(new.state, TaskState::Hidden);
    assert_eq!(new.spawned_tick, w.tick() - 1);
    assert!(w.grid().is_free(new.tile));
    let live: Vec<_> = w
        .tasks()
        .iter()
        .filter(|t| t.state != TaskState::Gathered)
        .collect();
    assert_eq!(live.len(), w.params().tasks as usize);
    assert_eq!(
        live.iter().filter(|t| t.tile == new.tile).count(),
        1,
        "no tile holds two tasks"
    );
    assert_eq!(w.tasks()[gathered as usize].state, TaskState::Gathered);
    new.tile
}

#[test]
fn a_gathered_task_respawns_on_a_free_tile_unknown_to_the_team() {
    let (w, task, known) = assign_and_gather(2.0);
    let tile = check_spawn(&w, task);
    assert!(known.len() < w.grid().len(), "some tile is still unknown");
    assert!(!known.contains(&tile), "respawned on known tile {tile}");
}

#[test]
fn with_every_tile_known_a_task_still_respawns_on_a_free_empty_tile() {
    let (w, task, known) = assign_and_gather(20.0);
    assert_eq!(known.len(), w.grid().len());
    check_spawn(&w, task);
}

#[test]
fn a_gatherer_gathers_only_its_own_assigned_task() {
    // Walk the gatherer over every task tile while nothing is assigned to it: nothing happens.
    let mut w = World::new(&small(3, 1.0)).unwrap();
    let g = AgentId::gatherer(0);
    let grid = w.grid().clone();
    let mut d = Distances::new(&grid);
    let goals: Vec<Tile> = w.tasks().iter().map(|t| t.tile).collect();
    for goal in goals {
        while w.position(g) != Some(goal) {
            w.observe();
            let next = d.step_toward(&grid, w.position(g).unwrap(), goal).unwrap();
            w.handle_step(g, &Step::through(vec![next])).unwrap();
            w.end_tick();
        }
    }
    assert!(w.tasks().iter().all(|t| t.state != TaskState::Gathered));
    assert_eq!(w.report().mission.gathered, 0);
    w.check_invariant().unwrap();
}

fn mission(seed: u64, perpetual: bool) -> Params {
    let mut p = Params::paper();
    p.grid_width = 12;
    p.grid_height = 12;
    p.hunters = 3;
    p.gatherers = 2;
    p.tasks = 5;
    p.iterations = 150;
    p.hunter_patience = 8;
    p.start = StartPlacement::Random;
    p.perpetual = perpetual;
    p.seed = seed;
    p
}

#[test]
fn the_task_invariant_holds_after_every_phase_of_honest_missions() {
    let (mut agreements, mut gathered, mut phases) = (0, 0, 0);
    for (seed, perpetual) in [(0, true), (1, true), (2, true), (3, false)] {
        let mut w = World::new(&mission(seed, perpetual)).unwrap();
        let mut team = Team::new(&w);
        while !w.finished() {
            team.tick(&mut w, |w, phase| {
                phases += 1;
                if let Err(e) = w.check_invariant() {
                    panic!("seed {seed}, tick {}, after {phase:?}: {e}", w.tick());
                }
                if phase == Phase::Move && perpetual {
                    let live = w
                        .tasks()
                        .iter()
                        .filter(|t| t.state != TaskState::Gathered)
                        .count();
                    assert_eq!(live, 5);
                }
            });
        }
        let m = w.report().mission;
        assert_eq!(
            m.invalid_messages, 0,
            "seed {seed}: honest agents send nothing the world refuses"
        );
        assert_eq!(team.refused, 0, "seed {seed}");
        assert_eq!(
            m.gathered,
            w.tasks()
                .iter()
                .filter(|t| t.state == TaskState::Gathered)
                .count() as u32
        );
        if perpetual {
            assert_eq!(m.tasks_spawned, m.gathered);
        }
        agreements += m.agreements;
        gathered += m.gathered;
    }
    assert!(
        agreements > 0 && gathered > 0,
        "the missions traded tasks: {agreements} agreements, {gathered} gathered"
    );
    assert!(phases >= 5 * 150 * 3);
}
