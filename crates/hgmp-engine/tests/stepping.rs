//! A mission stepped tick by tick: with no move chosen it is `run_inproc`'s, digest for digest and
//! byte for byte; chosen moves are taken when legal and refused (the agent stays) otherwise, and
//! whatever is chosen, no task is lost or counted twice and no message is refused; under every
//! built-in allocator.

use hgmp_engine::output::to_json;
use hgmp_engine::stepping::{Refused, Stepper, holding};
use hgmp_model::messages::Role;
use hgmp_model::params::{Allocator, Obstacles, Params, Scheme};

fn configs() -> Vec<Params> {
    let mut out = Vec::new();
    for seed in 0..2 {
        let mut p = Params::paper();
        p.seed = seed;
        p.iterations = 400;
        out.push(p.clone());
        let mut single = p.clone();
        single.scheme = Scheme::SingleType;
        out.push(single);
        let mut lossy = p.clone();
        lossy.comms.latency_to_hunter = 2;
        lossy.comms.loss = 0.2;
        lossy.comms.timeout = 4;
        out.push(lossy);
        let mut blocked = p.clone();
        blocked.obstacles = Obstacles::Random { density: 0.2 };
        blocked.speed_gatherer = 2;
        out.push(blocked);
        let mut once = p.clone();
        once.perpetual = false;
        once.tasks = 5;
        out.push(once);
        // The other built-in allocators: gatherer-side ones (greedy, CBBA) and hunter-side.
        for a in &Allocator::BUILT_IN[1..] {
            let mut other = p.clone();
            other.allocator = a.clone();
            out.push(other);
        }
    }
    out
}

#[test]
fn an_allocator_not_registered_is_refused() {
    let mut p = Params::paper();
    p.allocator = Allocator::Own("nobody-registered-this".into());
    let err = Stepper::new(&p).unwrap_err().to_string();
    assert!(err.contains("nobody-registered-this"), "{err}");
}

#[test]
fn with_no_move_chosen_it_is_run_inproc() {
    for p in configs() {
        let mut expected = Vec::new();
        let report = hgmp_engine::run_inproc_observed(&p, |w| expected.push(w.digest())).unwrap();
        let mut s = Stepper::new(&p).unwrap();
        s.check_every_tick(true);
        let mut got = Vec::new();
        while !s.finished() {
            s.advance(|w| got.push(w.digest()));
        }
        assert_eq!(got, expected, "{p:?}");
        assert_eq!(to_json(&p, &s.report()), to_json(&p, &report));
    }
}

/// A small deterministic generator for the chosen moves (the test's own, not the model's).
fn next(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

#[test]
fn chosen_moves_are_taken_when_legal_and_lose_no_task() {
    for p in configs() {
        let mut s = Stepper::new(&p).unwrap();
        s.check_every_tick(true);
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64 ^ p.seed;
        let (mut taken, mut refused) = (0, 0);
        while !s.finished() {
            let n = s.steps().len();
            let mut chosen = Vec::new();
            for slot in (0..n).filter(|k| k % 2 == 0) {
                let id = s.steps()[slot].0;
                let from = s.world().position(id).unwrap();
                let grid = s.world().grid();
                let options = grid.neighbors(from);
                let options = options.as_slice();
                let r = next(&mut rng) as usize % (options.len() + 1);
                let to = options.get(r).map(|&(t, _)| t);
                let held = id.role == Role::Hunter && holding(&s.agents()[slot]).is_some();
                match s.choose_move(slot, to) {
                    Ok(()) => {
                        taken += 1;
                        assert!(!held || to.is_none());
                        chosen.push((id, to.unwrap_or(from)));
                    }
                    Err(Refused::Holding) => {
                        refused += 1;
                        assert!(held);
                        chosen.push((id, from));
                    }
                    Err(e) => panic!("{e:?} for a neighbour of {from}"),
                }
            }
            assert_eq!(
                s.choose_move(n, None),
                Err(Refused::NoAgent),
                "no agent past the last slot"
            );
            s.advance(|w| {
                for (id, tile) in &chosen {
                    assert_eq!(w.position(*id), Some(*tile), "{id}");
                }
                w.check_invariant().unwrap();
            });
        }
        let r = s.report();
        assert!(taken > 100, "{taken} moves taken");
        assert_eq!((r.tasks.lost, r.tasks.duplicated), (0, 0));
        assert_eq!(r.tasks.invariant_breaks, 0);
        assert_eq!(r.mission.invalid_messages, 0, "{refused} refused moves");
    }
}

#[test]
fn a_move_off_the_neighbours_is_refused_and_the_agent_stays() {
    let p = Params::paper();
    let mut s = Stepper::new(&p).unwrap();
    let id = s.steps()[0].0;
    let from = s.world().position(id).unwrap();
    assert_eq!(s.choose_move(0, Some(from)), Err(Refused::NotANeighbour));
    let far = (from + 2 * p.grid_width) % (p.grid_width * p.grid_height);
    assert_eq!(s.choose_move(0, Some(far)), Err(Refused::NotANeighbour));
    assert_eq!(
        s.choose_move(0, Some(u32::MAX)),
        Err(Refused::NotANeighbour)
    );
    s.advance(|w| assert_eq!(w.position(id), Some(from)));
}

/// A plan of kills within ticks (each phase's cut), an absence and a stop, with restarts: what
/// a stepped mission must play as [`hgmp_engine::run_inproc_faulted`] does.
fn plan_for(p: &Params) -> hgmp_model::fault_plan::FaultPlan {
    use hgmp_model::faults::{Cut, FaultEvent, FaultKind};
    use hgmp_model::messages::AgentId;
    let ev = |tick, agent, kind, duration, phase| FaultEvent {
        tick,
        agent,
        kind,
        duration,
        phase,
    };
    // By slot, so that a team of generalists is hit too; the last slots are gatherers when
    // there are any.
    let team = p.agents();
    let a = |k: usize| -> AgentId { team[k % team.len()] };
    let last = |k: usize| -> AgentId { team[team.len() - 1 - k % team.len()] };
    let mut schedule = vec![
        ev(40, last(0), FaultKind::Kill, None, Cut::Observe),
        ev(60, a(1), FaultKind::Kill, None, Cut::Negotiate),
        ev(90, last(1), FaultKind::Kill, None, Cut::Move),
        ev(120, a(2), FaultKind::Stop, Some(15), Cut::Observe),
        ev(150, a(0), FaultKind::Kill, None, Cut::Announce),
    ];
    for (k, c) in Cut::ALL.into_iter().enumerate() {
        schedule.push(ev(200 + 20 * k as u32, last(k), FaultKind::Kill, None, c));
    }
    let rule = hgmp_model::fault_plan::RejoinRule {
        restart: true,
        max: 20,
        backoff_ticks: 5,
    };
    hgmp_model::fault_plan::FaultPlan::new(&p.agents(), schedule, p.iterations, |_| rule)
}

#[test]
fn with_a_fault_plan_and_no_move_chosen_it_is_run_inproc_faulted() {
    let mut lost_ticks = 0;
    for p in configs() {
        let mut expected = Vec::new();
        let report =
            hgmp_engine::run_inproc_faulted(&p, plan_for(&p), |w| expected.push(w.digest()))
                .unwrap();
        assert!(
            report.faults.injected > 5,
            "the plan did little: {:?}",
            report.faults
        );
        let registry = hgmp_engine::alloc::Registry::built_in();
        let mut s = Stepper::playing(&p, &registry, Some(plan_for(&p))).unwrap();
        s.check_every_tick(true);
        let mut got = Vec::new();
        while !s.finished() {
            // An agent out of this tick has no step: its move cannot be chosen.
            for slot in 0..s.agents().len() {
                let id = s.agents()[slot].id();
                if s.steps().iter().all(|(a, _)| *a != id) {
                    assert_eq!(s.choose_move(slot, None), Err(Refused::NoAgent));
                    lost_ticks += 1;
                }
            }
            s.advance(|w| got.push(w.digest()));
        }
        assert_eq!(got, expected, "{p:?}");
        assert_eq!(to_json(&p, &s.report()), to_json(&p, &report));
    }
    assert!(
        lost_ticks > 0,
        "no agent was ever out of a tick: nothing tested"
    );
}

#[test]
fn chosen_moves_under_a_fault_plan_are_taken_and_lose_no_task() {
    let registry = hgmp_engine::alloc::Registry::built_in();
    for p in configs().into_iter().take(5) {
        let mut s = Stepper::playing(&p, &registry, Some(plan_for(&p))).unwrap();
        s.check_every_tick(true);
        let mut rng = 0x2545_f491_4f6c_dd1d_u64 ^ p.seed;
        let (mut taken, mut out) = (0, 0);
        while !s.finished() {
            let mut chosen = Vec::new();
            for slot in 0..s.agents().len() {
                let id = s.agents()[slot].id();
                let here = s.steps().iter().any(|(a, _)| *a == id);
                let from = s.world().position(id).unwrap();
                let options = s.world().grid().neighbors(from);
                let options = options.as_slice();
                let to = options
                    .get(next(&mut rng) as usize % (options.len() + 1))
                    .map(|&(t, _)| t);
                match s.choose_move(slot, to) {
                    Ok(()) => {
                        taken += 1;
                        chosen.push((id, to.unwrap_or(from)));
                    }
                    Err(Refused::Holding) => {}
                    Err(Refused::NoAgent) if !here => out += 1,
                    Err(e) => panic!("{e:?} for {id} at {from}"),
                }
            }
            s.advance(|w| {
                for (id, tile) in &chosen {
                    assert_eq!(w.position(*id), Some(*tile), "{id}");
                }
                w.check_invariant()
                    .unwrap_or_else(|e| panic!("tick {}: {e}", w.tick()));
            });
        }
        let r = s.report();
        assert!(
            taken > 100 && out > 0,
            "{taken} moves taken, {out} agents out"
        );
        assert_eq!((r.tasks.lost, r.tasks.duplicated), (0, 0), "{p:?}");
        assert_eq!(r.tasks.invariant_breaks, 0, "{p:?}");
        assert!(r.faults.injected > 5);
    }
}
