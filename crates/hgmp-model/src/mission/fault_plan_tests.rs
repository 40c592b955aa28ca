//! Tests of fault_plan.rs.
use crate::mission::fault_plan::*;

fn team() -> Vec<AgentId> {
    vec![AgentId::hunter(0), AgentId::hunter(1), AgentId::gatherer(0)]
}

fn ev(tick: u32, agent: AgentId, kind: FaultKind, duration: Option<u32>) -> FaultEvent {
    FaultEvent {
        tick,
        agent,
        kind,
        duration,
        phase: Cut::Observe,
    }
}

fn restart(max: u32, backoff_ticks: u32) -> RejoinRule {
    RejoinRule {
        restart: true,
        max,
        backoff_ticks,
    }
}

/// Every tick of the mission played: (tick, agent, outcome) of what changed or was skipped.
fn play(plan: &mut FaultPlan, ticks: u32) -> Vec<(u32, AgentId, Result<Change, Skip>)> {
    (0..ticks)
        .flat_map(|t| plan.begin_tick(t))
        .map(|p| (p.tick, p.agent, p.outcome))
        .collect()
}

#[test]
fn a_kill_loses_the_agent_and_its_rule_brings_it_back() {
    let g = AgentId::gatherer(0);
    let mut plan = FaultPlan::new(
        &team(),
        vec![
            ev(10, g, FaultKind::Kill, None),
            ev(20, g, FaultKind::Kill, None),
        ],
        100,
        |_| restart(5, 2),
    );
    assert_eq!(
        play(&mut plan, 100),
        vec![
            (10, g, Ok(Change::Lost(Cut::Observe))),
            // Backoff 2, doubled after the first restart.
            (13, g, Ok(Change::Rejoined)),
            (20, g, Ok(Change::Lost(Cut::Observe))),
            (25, g, Ok(Change::Rejoined)),
        ]
    );
}

#[test]
fn no_restart_left_and_a_kill_of_a_lost_agent_does_nothing() {
    let h = AgentId::hunter(1);
    let mut plan = FaultPlan::new(
        &team(),
        vec![
            ev(5, h, FaultKind::Crash, None),
            ev(7, h, FaultKind::Kill, None),
            ev(9, h, FaultKind::Rejoin, None),
            ev(12, h, FaultKind::Rejoin, None),
        ],
        100,
        |_| restart(1, 5),
    );
    assert_eq!(
        play(&mut plan, 100),
        vec![
            (5, h, Ok(Change::Lost(Cut::Observe))),
            (7, h, Err(Skip::Lost)),
            // An explicit rejoin before the rule's (at 11) takes its place.
            (9, h, Ok(Change::Rejoined)),
            (12, h, Err(Skip::NotLost)),
        ]
    );
}

#[test]
fn stop_and_silence_make_absences_that_end() {
    let (h, g) = (AgentId::hunter(0), AgentId::gatherer(0));
    let mut plan = FaultPlan::new(
        &team(),
        vec![
            ev(3, g, FaultKind::Stop, Some(4)),
            ev(5, g, FaultKind::Silence, Some(2)),
            ev(7, g, FaultKind::Continue, None),
            ev(8, g, FaultKind::Continue, None),
            ev(4, h, FaultKind::Silence, Some(3)),
            ev(6, h, FaultKind::Kill, None),
            ev(9, h, FaultKind::Stop, None),
        ],
        50,
        |_| RejoinRule::default(),
    );
    assert!(!plan.stopped(g));
    let all = play(&mut plan, 50);
    assert_eq!(
        all,
        vec![
            (3, g, Ok(Change::Absent)),
            (4, h, Ok(Change::Absent)),
            (5, g, Err(Skip::Absent)),
            // A kill ends an absence: the agent is lost.
            (6, h, Ok(Change::Lost(Cut::Observe))),
            (7, g, Ok(Change::Back)),
            (8, g, Err(Skip::NotStopped)),
            (9, h, Err(Skip::Lost)),
        ]
    );
}

#[test]
fn a_silence_runs_out_by_itself_and_a_stop_without_continue_lasts() {
    let (h, g) = (AgentId::hunter(0), AgentId::gatherer(0));
    let mut plan = FaultPlan::new(
        &team(),
        vec![
            ev(2, h, FaultKind::Silence, Some(3)),
            ev(4, g, FaultKind::Stop, None),
        ],
        20,
        |_| restart(5, 0),
    );
    let mut seen = Vec::new();
    for t in 0..20 {
        for p in plan.begin_tick(t) {
            seen.push((t, p.agent, p.cause == Cause::AbsenceOver, p.outcome));
        }
        if t == 10 {
            assert!(plan.stopped(g));
        }
    }
    assert_eq!(
        seen,
        vec![
            (2, h, false, Ok(Change::Absent)),
            (4, g, false, Ok(Change::Absent)),
            (5, h, true, Ok(Change::Back)),
        ]
    );
}

#[test]
fn an_unplanned_loss_restarts_by_the_same_rule() {
    let h = AgentId::hunter(0);
    let mut plan = FaultPlan::new(&team(), Vec::new(), 100, |_| restart(5, 1));
    assert!(!plan.is_empty(), "it restarts agents");
    plan.begin_tick(0);
    plan.lost(h, 0, true);
    assert_eq!(plan.begin_tick(1), vec![]);
    let back = plan.begin_tick(2);
    assert_eq!(back.len(), 1);
    assert_eq!((back[0].agent, back[0].cause), (h, Cause::Restart));
    // Not restarted when its policy does not want it; back by itself.
    plan.lost(h, 3, false);
    assert!((4..50).all(|t| plan.begin_tick(t).is_empty()));
    plan.rejoined(h);
    plan.lost(h, 50, true);
    // The second restart: backoff 1 doubled.
    assert!(plan.begin_tick(52).is_empty());
    assert_eq!(plan.begin_tick(53).len(), 1);
    assert!(FaultPlan::new(&team(), Vec::new(), 100, |_| RejoinRule::default()).is_empty());
}

#[test]
fn what_a_process_plays_itself_follows_the_plan() {
    let (h, g) = (AgentId::hunter(0), AgentId::gatherer(0));
    let plan = FaultPlan::new(
        &team(),
        vec![
            ev(10, h, FaultKind::Silence, Some(5)),
            ev(12, h, FaultKind::Crash, None),
            ev(30, h, FaultKind::Crash, None),
            ev(40, h, FaultKind::Stop, None),
            ev(44, h, FaultKind::Crash, None),
            ev(5, g, FaultKind::Stop, Some(3)),
            ev(8, g, FaultKind::Continue, None),
        ],
        100,
        |_| restart(5, 0),
    );
    let hp = plan.self_played(h, 0);
    assert_eq!(hp.crashes, vec![12, 30, 44]);
    assert_eq!(hp.absences, vec![(10, Some(12)), (40, Some(44))]);
    // A process started at 31 (after the second crash) sees only what comes after.
    assert_eq!(plan.self_played(h, 31).crashes, vec![44]);
    assert_eq!(plan.self_played(g, 0).absences, vec![(5, Some(8))]);
}

#[test]
fn the_rule_gives_the_rejoin_tick() {
    let r = restart(3, 4);
    assert_eq!(r.rejoin_tick(10, 0), Some(15));
    assert_eq!(r.rejoin_tick(10, 1), Some(19));
    assert_eq!(r.rejoin_tick(10, 3), None);
    assert_eq!(restart(99, 0).rejoin_tick(u32::MAX, 40), Some(u32::MAX));
    assert_eq!(RejoinRule::default().rejoin_tick(1, 0), None);
    for s in Skip::ALL {
        assert_eq!(Skip::from_word(s.word()), Some(s));
    }
    for c in Cut::ALL {
        assert_eq!(Cut::from_name(c.name()), Some(c));
        assert_eq!(Cut::from_phase(c.phase()), Some(c));
    }
    assert!(Cut::Move.takes_part_in(4) && !Cut::Move.takes_part_in(5));
}

#[test]
fn a_kill_of_an_absent_agent_loses_it_before_its_tick() {
    let (h, g) = (AgentId::hunter(0), AgentId::gatherer(0));
    let at_end = |tick, agent| FaultEvent {
        phase: Cut::End,
        ..ev(tick, agent, FaultKind::Kill, None)
    };
    let schedule = vec![ev(2, g, FaultKind::Stop, None), at_end(4, g), at_end(4, h)];
    let mut plan = FaultPlan::new(&team(), schedule, 10, |_| RejoinRule::default());
    let played = play(&mut plan, 10);
    let kill = |agent| {
        played
            .iter()
            .find(|e| e.0 == 4 && e.1 == agent)
            .map(|e| e.2)
    };
    assert_eq!(kill(g), Some(Ok(Change::Lost(Cut::Observe))), "stopped");
    assert_eq!(kill(h), Some(Ok(Change::Lost(Cut::End))), "present");
}
