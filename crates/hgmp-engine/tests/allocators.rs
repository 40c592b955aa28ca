//! Every allocator on the same seeded worlds: the task invariant holds at every tick, the same
//! seed gives the same mission, tasks get gathered, and the report says which allocator ran.

use hgmp_engine::alloc::Registry;
use hgmp_engine::inproc::InProc;
use hgmp_engine::{run, run_inproc};
use hgmp_model::params::{Allocator, Params};
use hgmp_model::world::World;

fn mission(allocator: Allocator, seed: u64) -> Params {
    let mut p = Params::paper();
    p.allocator = allocator;
    p.seed = seed;
    p.iterations = 400;
    p
}

/// Run `p` checking the invariant at every tick; the digests and the report.
fn checked(p: &Params) -> (Vec<u64>, hgmp_model::metrics::Report) {
    let mut world = World::new(p).unwrap();
    world.check_every_tick(true);
    let mut t = InProc::with_registry(&world, &Registry::built_in()).unwrap();
    let mut digests = Vec::new();
    let report = run(&mut world, &mut t, |w| {
        w.check_invariant()
            .unwrap_or_else(|e| panic!("{}: {e}", p.allocator.name()));
        digests.push(w.digest());
    })
    .unwrap();
    (digests, report)
}

#[test]
fn every_allocator_keeps_the_task_invariant_and_gathers() {
    for a in Allocator::BUILT_IN {
        for seed in 0..2 {
            let p = mission(a.clone(), seed);
            let (_, r) = checked(&p);
            let name = a.name();
            assert_eq!(r.tasks.lost, 0, "{name}");
            assert_eq!(r.tasks.duplicated, 0, "{name}");
            assert_eq!(r.tasks.invariant_breaks, 0, "{name}");
            assert!(
                r.mission.gathered > 0,
                "{name} seed {seed} gathered nothing"
            );
            assert_eq!(r.mission.invalid_messages, 0, "{name}");
            match a {
                Allocator::HunterGatherer => assert!(r.mission.allocation.is_none()),
                _ => assert_eq!(r.mission.allocation.as_ref().unwrap().allocator, name),
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_mission_for_every_allocator() {
    for a in Allocator::BUILT_IN {
        let p = mission(a, 3);
        let (d1, r1) = checked(&p);
        let (d2, r2) = checked(&p);
        assert_eq!(d1, d2);
        assert_eq!(
            serde_json::to_string(&r1).unwrap(),
            serde_json::to_string(&r2).unwrap()
        );
    }
}

#[test]
fn an_imperfect_network_keeps_every_allocator_whole() {
    for a in Allocator::BUILT_IN {
        let mut p = mission(a.clone(), 1);
        p.comms.latency_to_hunter = 2;
        p.comms.latency_to_gatherer = 1;
        p.comms.loss = 0.1;
        p.comms.timeout = 4;
        let (_, r) = checked(&p);
        assert_eq!(r.tasks.lost + r.tasks.duplicated, 0, "{}", a.name());
        assert!(r.mission.gathered > 0, "{}", a.name());
    }
}

#[test]
fn a_user_allocator_needs_its_registry() {
    let mut p = mission(Allocator::Own("mine".into()), 0);
    p.iterations = 50;
    let e = run_inproc(&p).unwrap_err().to_string();
    assert!(e.contains("\"mine\"") && e.contains("greedy"), "{e}");
    let mut reg = Registry::built_in();
    reg.register("mine", |_| Box::new(hgmp_model::greedy::Greedy))
        .unwrap();
    let r = hgmp_engine::run_inproc_in(&p, &reg).unwrap();
    assert_eq!(r.mission.allocation.unwrap().allocator, "mine");
    assert!(
        reg.register("greedy", |_| Box::new(hgmp_model::greedy::Greedy))
            .is_err()
    );
    assert!(
        reg.register("mine", |_| Box::new(hgmp_model::greedy::Greedy))
            .is_err()
    );
}
