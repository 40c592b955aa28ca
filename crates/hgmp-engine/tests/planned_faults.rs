//! The in-process engine playing fault plans (docs/model.md, "Faults"): a lost agent takes no
//! part from its tick and its tasks go back (a gatherer's after its recovery window), an absent
//! one keeps its state and its tasks and is offered nothing, a kill within a tick uses the
//! agent's messages before its phase only, and a restarted agent rejoins at the tick its rule
//! gives, with a gatherer's tasks handed back.

use hgmp_engine::inproc::InProc;
use hgmp_engine::playbook::Playbook;
use hgmp_model::fault_plan::{FaultPlan, RejoinRule};
use hgmp_model::faults::{Cut, FaultEvent, FaultKind};
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::{TaskState, World};

fn ev(tick: u32, agent: AgentId, kind: FaultKind, duration: Option<u32>) -> FaultEvent {
    FaultEvent {
        tick,
        agent,
        kind,
        duration,
        phase: Cut::Observe,
    }
}

fn paper(seed: u64) -> Params {
    let mut p = Params::paper();
    p.seed = seed;
    p.iterations = 400;
    p.gatherer_queue = 10;
    p
}

/// Run `p` playing `schedule` with `rule`, calling `on_tick` after every tick.
fn run(
    p: &Params,
    schedule: Vec<FaultEvent>,
    rule: RejoinRule,
    mut on_tick: impl FnMut(&World),
) -> Report {
    let mut world = World::new(p).unwrap();
    world.check_every_tick(true);
    let plan = FaultPlan::new(&p.agents(), schedule, p.iterations, |_| rule);
    let mut t = InProc::new(&world).playing(Playbook::Plan(plan));
    hgmp_engine::run(&mut world, &mut t, |w| {
        w.check_invariant()
            .unwrap_or_else(|e| panic!("tick {}: {e}", w.tick()));
        on_tick(w);
    })
    .unwrap()
}

fn assigned_to(w: &World, id: AgentId) -> usize {
    w.tasks()
        .iter()
        .filter(|t| t.state == TaskState::Assigned { agent: id })
        .count()
}

#[test]
fn an_absent_gatherer_keeps_its_tasks_and_its_place_and_comes_back_with_them() {
    let g = AgentId::gatherer(0);
    let mut kept = 0;
    for seed in 0..4 {
        let p = paper(seed);
        let (mut tile, mut tasks) = (None, 0);
        let schedule = vec![
            ev(150, g, FaultKind::Stop, Some(50)),
            ev(200, g, FaultKind::Continue, None),
        ];
        let report = run(&p, schedule, RejoinRule::default(), |w| match w.tick() {
            // After tick 150: absent.
            151 => {
                tile = w.position(g);
                tasks = assigned_to(w, g);
                assert_eq!(w.absent(g), Some(true));
            }
            152..=200 => {
                assert_eq!(w.position(g), tile, "seed {seed}: an absent gatherer moved");
                assert_eq!(
                    assigned_to(w, g),
                    tasks,
                    "seed {seed}: its tasks stay its own"
                );
                assert_eq!(w.alive(g), Some(true));
            }
            201 => assert_eq!(w.absent(g), Some(false)),
            _ => {}
        });
        kept += tasks;
        assert_eq!(report.mission.agents_lost, 0);
        assert_eq!(
            report.faults.injected, 1,
            "the stop; its continue is not counted"
        );
        assert_eq!((report.tasks.lost, report.tasks.duplicated), (0, 0));
        assert!(report.degraded.is_empty());
    }
    assert!(
        kept > 0,
        "the gatherer never had a task when it stopped: nothing tested"
    );
}

#[test]
fn an_absent_hunter_is_offered_nothing_and_keeps_what_it_holds() {
    let mut held = 0;
    for seed in 0..6 {
        let p = paper(seed);
        let schedule: Vec<FaultEvent> = (0..4)
            .map(|i| ev(100, AgentId::hunter(i), FaultKind::Silence, Some(40)))
            .collect();
        let mut holding = [None; 4];
        run(&p, schedule, RejoinRule::default(), |w| {
            let held_by = |i: u32| {
                w.tasks()
                    .iter()
                    .find(|t| t.state == TaskState::Held { hunter: i })
                    .map(|t| t.id)
            };
            if w.tick() == 101 {
                for i in 0..4 {
                    holding[i as usize] = held_by(i);
                }
            }
            if (102..=140).contains(&w.tick()) {
                for i in 0..4 {
                    assert_eq!(held_by(i), holding[i as usize], "seed {seed} hunter {i}");
                }
                assert!(w.board().is_empty(), "absent hunters announce nothing");
            }
        });
        held += holding.iter().flatten().count();
    }
    assert!(
        held > 0,
        "no hunter held a task when it went silent: nothing tested"
    );
}

#[test]
fn a_killed_agent_takes_no_part_from_its_tick_and_rejoins_by_its_rule() {
    let g = AgentId::gatherer(0);
    let mut recovered = 0;
    for seed in 0..8 {
        let p = paper(seed);
        let rule = RejoinRule {
            restart: true,
            max: 5,
            backoff_ticks: 3,
        };
        let mut at_loss = 0;
        let report = run(&p, vec![ev(120, g, FaultKind::Kill, None)], rule, |w| {
            match w.tick() {
                121 => {
                    assert_eq!(w.alive(g), Some(false));
                    assert_eq!(w.last_tick().lost, vec![g]);
                    at_loss = assigned_to(w, g);
                }
                // Lost in 120, back at 120 + 1 + 3.
                122..=124 => assert_eq!(w.alive(g), Some(false)),
                125 => assert_eq!(w.alive(g), Some(true)),
                _ => {}
            }
        });
        let a = report.agent(g).unwrap();
        assert_eq!((a.lost_at, a.rejoined_at), (Some(120), Some(124)));
        assert_eq!(report.mission.tasks_recovered as usize, at_loss);
        assert_eq!(report.faults.detections[0].how, "plan");
        assert_eq!(report.faults.recoveries[0].how, "restart");
        recovered += at_loss;
    }
    assert!(
        recovered > 0,
        "nothing to recover in any seed: nothing tested"
    );
}

#[test]
fn a_kill_within_a_tick_uses_what_came_before_its_phase() {
    // A hunter killed before its move still announced in that tick; before its announcement,
    // it did not.
    let mut announced = [0, 0];
    for seed in 0..8 {
        for (k, phase) in [Cut::Move, Cut::Announce].into_iter().enumerate() {
            let p = paper(seed);
            let kills: Vec<FaultEvent> = (0..4)
                .map(|i| FaultEvent {
                    phase,
                    ..ev(200, AgentId::hunter(i), FaultKind::Kill, None)
                })
                .collect();
            run(&p, kills, RejoinRule::default(), |w| {
                if w.tick() == 201 {
                    announced[k] += w.board().len();
                    // Lost at the end of tick 200.
                    assert_eq!(w.last_tick().lost.len(), 4);
                    assert!((0..4).all(|i| w.alive(AgentId::hunter(i)) == Some(false)));
                }
            });
        }
    }
    assert!(announced[0] > 0, "no hunter ever held a task at tick 200");
    assert_eq!(announced[1], 0);
}

#[test]
fn a_plan_without_faults_is_the_mission_without_them() {
    let p = paper(3);
    let plain = hgmp_engine::run_inproc_observed(&p, |_| {}).unwrap();
    let rule = RejoinRule {
        restart: true,
        max: 5,
        backoff_ticks: 0,
    };
    let planned = run(&p, Vec::new(), rule, |_| {});
    assert_eq!(
        hgmp_engine::output::to_json(&p, &plain),
        hgmp_engine::output::to_json(&p, &planned)
    );
}
