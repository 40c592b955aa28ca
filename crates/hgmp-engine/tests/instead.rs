//! `Registry::instead`: an allocator brought by the gatherer itself (a Python gatherer process)
//! takes the place of the mission's gatherer-side allocator, whatever its name; a mission whose
//! gatherers have none is refused.

use hgmp_engine::alloc::{AllocError, Registry};
use hgmp_engine::run_inproc_in;
use hgmp_model::allocator::{Decision, GathererAllocator, Turn};
use hgmp_model::greedy::Greedy;
use hgmp_model::params::{Allocator, Params};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

fn mission(allocator: Allocator) -> Params {
    let mut p = Params::paper();
    p.allocator = allocator;
    p.seed = 3;
    p.iterations = 300;
    p
}

/// Greedy, counting its turns.
struct Counted(Arc<AtomicU32>);

impl GathererAllocator for Counted {
    fn decide(&mut self, turn: &Turn) -> Decision {
        self.0.fetch_add(1, Ordering::Relaxed);
        Greedy.decide(turn)
    }
}

#[test]
fn it_takes_the_place_of_any_gatherer_side_allocator() {
    let greedy = run_inproc_in(&mission(Allocator::Greedy), &Registry::built_in()).unwrap();
    for named in [
        Allocator::Greedy,
        Allocator::Cbba,
        Allocator::Own("not-known-here".into()),
    ] {
        let turns = Arc::new(AtomicU32::new(0));
        let t = turns.clone();
        let registry = Registry::built_in().instead(move |_| Box::new(Counted(t.clone())));
        let p = mission(named.clone());
        registry.check(&p).unwrap();
        let r = run_inproc_in(&p, &registry).unwrap();
        // Two gatherers, every tick.
        assert_eq!(turns.load(Ordering::Relaxed), 2 * 300, "{named:?}");
        // Greedy decided: the greedy mission, under the mission's name.
        let mut a = r.mission.allocation.clone().unwrap();
        assert_eq!(a.allocator, named.name());
        a.allocator = "greedy".into();
        assert_eq!(Some(a), greedy.mission.allocation, "{named:?}");
        assert_eq!(r.mission.gathered, greedy.mission.gathered, "{named:?}");
    }
}

#[test]
fn a_mission_whose_gatherers_have_none_is_refused() {
    let registry = Registry::built_in().instead(|_| Box::new(Greedy));
    for named in [
        Allocator::HunterGatherer,
        Allocator::Ssi,
        Allocator::Central,
    ] {
        let e = registry.check(&mission(named.clone())).unwrap_err();
        assert_eq!(
            e,
            AllocError::NoSeat {
                name: named.name().into()
            }
        );
        assert!(
            e.to_string().contains(&format!("{:?}", named.name())),
            "{e}"
        );
    }
}
