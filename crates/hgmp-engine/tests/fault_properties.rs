//! Random missions (every knob, both schemes, imperfect networks too) under random fault plans
//! (kills at any phase, crashes, stops with and without their continue, silences, rejoins,
//! restart rules with backoff), in-process: at every tick the task-state invariant holds,
//! nothing is lost or counted twice, nothing is held by or assigned to a lost agent once its
//! recovery window is over, and an absent agent does not move (`support::fault_cases`).

mod support;

use hgmp_model::world::World;
use proptest::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};
use support::fault_cases;

const CASES: u32 = 2000;

#[test]
fn faulted_missions_keep_every_task() {
    let config = ProptestConfig {
        cases: CASES,
        ..ProptestConfig::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    // Missions that lost an agent at least once, of the cases run.
    let (run, faulted) = (AtomicU32::new(0), AtomicU32::new(0));
    let result = runner.run(&fault_cases::case(), |case| {
        let world = World::new(&case.params);
        prop_assume!(world.is_ok(), "a refused config");
        if fault_cases::check(&case.params, world.unwrap(), case.plan()) {
            faulted.fetch_add(1, Ordering::Relaxed);
        }
        run.fetch_add(1, Ordering::Relaxed);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (run, faulted) = (run.into_inner(), faulted.into_inner());
    assert!(run >= CASES, "{run} cases run of {CASES}");
    assert!(
        faulted * 3 >= run,
        "only {faulted} of {run} missions lost an agent: the property tests little"
    );
}
