//! The launcher's book without processes or a world: the test tells it what the world said and
//! what the processes did, and reads what it asks for.

use super::*;
use hgmp_config::faults::{RestartMode, RestartRule};
use std::os::unix::process::ExitStatusExt;

use hgmp_model::messages::Role;

const H0: AgentId = AgentId {
    role: Role::Hunter,
    index: 0,
};
const H1: AgentId = AgentId {
    role: Role::Hunter,
    index: 1,
};
const G0: AgentId = AgentId {
    role: Role::Gatherer,
    index: 0,
};

fn rule(mode: RestartMode, max: u32, backoff_ticks: u32) -> Restart {
    Restart {
        default: RestartRule {
            mode,
            max,
            backoff_ticks,
        },
        agents: Vec::new(),
    }
}

fn fault(tick: u32, agent: AgentId, kind: FaultKind) -> FaultEvent {
    FaultEvent {
        tick,
        agent,
        kind,
        duration: None,
    }
}

fn exit_code(code: i32) -> ExitStatus {
    ExitStatus::from_raw(code << 8)
}

fn killed() -> ExitStatus {
    ExitStatus::from_raw(9)
}

fn exit(agent: AgentId, status: ExitStatus) -> Exit {
    Exit {
        agent,
        pid: 100 + agent.index,
        status,
    }
}

/// A team of two hunters and a gatherer, all started here.
fn book(schedule: Vec<FaultEvent>, restart: Restart) -> Launcher {
    Launcher::new(vec![H0, H1, G0], schedule, restart, false)
}

fn step(b: &mut Launcher, event: Event) -> Vec<Action> {
    b.handle(event, Instant::now());
    std::iter::from_fn(|| b.poll_action()).collect()
}

/// Started and running: the agents spawned and joined, the first look answered.
fn running(schedule: Vec<FaultEvent>, restart: Restart) -> Launcher {
    let mut b = book(schedule, restart);
    step(&mut b, Event::Ready);
    step(&mut b, Event::Looked(vec![]));
    step(&mut b, Event::Started);
    step(&mut b, Event::Looked(vec![]));
    b
}

fn tell(line: LauncherLine) -> Action {
    Action::Tell(line)
}

fn lost(agent: AgentId, tick: u32, exit: Option<ExitStatus>) -> Event {
    Event::Lost {
        agent,
        tick,
        how: crate::supervise::EXITED.into(),
        exit,
    }
}

/// Tick `tick` without faults: the look before `go`, answered with `exits`; what follows.
fn quiet_tick(b: &mut Launcher, tick: u32, exits: Vec<Exit>) -> Vec<Action> {
    assert_eq!(step(b, Event::Tick(tick)), vec![Action::Look]);
    step(b, Event::Looked(exits))
}

#[test]
fn the_agents_start_when_the_world_is_ready() {
    let mut b = book(vec![], Restart::default());
    assert!(!b.supervised());
    let spawn = |agent| Action::Spawn { agent, from: 0 };
    assert_eq!(
        step(&mut b, Event::Ready),
        vec![
            spawn(H0),
            spawn(H1),
            spawn(G0),
            Action::Mark("spawned"),
            Action::Look
        ]
    );
    // Once only.
    assert_eq!(step(&mut b, Event::Ready), vec![Action::Look]);
    let p = Progress {
        tick: 1,
        iterations: 9,
        gathered: 0,
        eta_t: 0.0,
    };
    assert_eq!(
        step(&mut b, Event::Progress(p)),
        vec![Action::Progress(p), Action::Look]
    );
    assert_eq!(step(&mut b, Event::Timer), vec![Action::Look]);
}

#[test]
fn a_child_that_dies_before_the_start_is_restarted_by_its_rule() {
    let mut b = book(vec![], rule(RestartMode::OnFailure, 1, 0));
    assert!(b.supervised());
    step(&mut b, Event::Ready);
    assert_eq!(
        step(&mut b, Event::Looked(vec![exit(H1, exit_code(1))])),
        vec![
            tell(LauncherLine::Died(H1, 101)),
            Action::Spawn { agent: H1, from: 0 }
        ]
    );
    assert_eq!(b.stop_reason.as_deref(), None);
    // Its one restart is used: the second death stops the mission.
    let why = "hunter:1 died before the mission started (exit status: 1) and has no restart left";
    assert_eq!(
        step(&mut b, Event::Looked(vec![exit(H1, exit_code(1))])),
        vec![
            tell(LauncherLine::Died(H1, 101)),
            tell(LauncherLine::Stop(why.into()))
        ]
    );
    assert_eq!(b.stop_reason.as_deref(), Some(why));
}

#[test]
fn a_child_that_dies_before_the_start_without_a_rule_stops_the_mission() {
    for (restart, status) in [
        (Restart::default(), killed()),
        // On failure only: a clean exit is not one.
        (rule(RestartMode::OnFailure, 5, 0), exit_code(0)),
    ] {
        let mut b = book(vec![], restart);
        step(&mut b, Event::Ready);
        let actions = step(&mut b, Event::Looked(vec![exit(G0, status)]));
        let why = format!(
            "gatherer:0 died before the mission started ({status}); no restart policy covers it \
             (see --restart)"
        );
        assert_eq!(
            actions,
            vec![
                tell(LauncherLine::Died(G0, 100)),
                tell(LauncherLine::Stop(why.clone()))
            ]
        );
        assert_eq!(b.stop_reason.as_deref(), Some(why.as_str()));
    }
    // The first reason is kept.
    let mut b = book(vec![], Restart::default());
    step(&mut b, Event::Ready);
    step(&mut b, Event::Looked(vec![exit(H0, killed())]));
    step(&mut b, Event::Looked(vec![exit(H1, killed())]));
    assert!(
        b.stop_reason
            .as_deref()
            .unwrap()
            .starts_with("hunter:0 died")
    );
}

#[test]
fn a_fault_is_played_at_its_tick_and_the_world_hears_of_it_before_go() {
    let schedule = vec![
        fault(3, H0, FaultKind::Kill),
        fault(3, H1, FaultKind::Stop),
        fault(5, H1, FaultKind::Continue),
        fault(5, G0, FaultKind::Crash),
    ];
    let mut b = running(schedule, Restart::default());
    assert!(b.supervised());
    assert_eq!(
        quiet_tick(&mut b, 2, vec![]),
        vec![tell(LauncherLine::Go(2, vec![])), Action::Look]
    );
    let play = |agent, signal| Action::Play { agent, signal };
    assert_eq!(
        step(&mut b, Event::Tick(3)),
        vec![play(H0, Some(Signal::Kill))]
    );
    // One fault at a time, in the schedule's order.
    assert_eq!(
        step(&mut b, Event::Played(Outcome::Done)),
        vec![play(H1, Some(Signal::Stop))]
    );
    assert_eq!(
        step(&mut b, Event::Played(Outcome::Done)),
        vec![Action::Look]
    );
    assert_eq!(b.stopped_agents(), vec![H1]);
    assert_eq!(
        step(&mut b, Event::Looked(vec![exit(H0, killed())])),
        vec![
            tell(LauncherLine::Died(H0, 100)),
            tell(LauncherLine::Go(3, vec![])),
            Action::Look
        ]
    );
    assert_eq!(
        step(&mut b, Event::Tick(5)),
        vec![play(H1, Some(Signal::Continue))]
    );
    // A crash is the agent's own: the launcher only asks whether its process runs.
    assert_eq!(
        step(&mut b, Event::Played(Outcome::Done)),
        vec![play(G0, None)]
    );
    assert_eq!(b.stopped_agents(), vec![]);
    step(&mut b, Event::Played(Outcome::Done));
    let played: Vec<(FaultKind, bool)> = b
        .journal
        .faults
        .iter()
        .map(|p| (p.fault.kind, p.executed))
        .collect();
    assert_eq!(
        played,
        vec![
            (FaultKind::Kill, true),
            (FaultKind::Stop, true),
            (FaultKind::Continue, true),
            (FaultKind::Crash, true)
        ]
    );
}

#[test]
fn a_fault_that_cannot_be_played_is_recorded_with_why() {
    let schedule = vec![
        fault(1, H0, FaultKind::Kill),
        fault(1, H1, FaultKind::Continue),
        fault(1, G0, FaultKind::Stop),
    ];
    let mut b = running(schedule, Restart::default());
    assert_eq!(
        step(&mut b, Event::Tick(1)),
        vec![Action::Play {
            agent: H0,
            signal: Some(Signal::Kill)
        }]
    );
    // H1 is not stopped: nothing to send, only whether it runs.
    assert_eq!(
        step(&mut b, Event::Played(Outcome::NotRunning)),
        vec![Action::Play {
            agent: H1,
            signal: None
        }]
    );
    step(&mut b, Event::Played(Outcome::Done));
    step(&mut b, Event::Played(Outcome::Failed("EPERM".into())));
    let notes: Vec<(bool, &str)> = b
        .journal
        .faults
        .iter()
        .map(|p| (p.executed, p.note.as_str()))
        .collect();
    assert_eq!(
        notes,
        vec![
            (false, "the agent's process was not running"),
            (false, "the agent was not stopped (restarted since?)"),
            (false, "EPERM")
        ]
    );
    assert_eq!(b.stopped_agents(), vec![], "a failed stop stops nothing");
    // An answer to no fault changes nothing.
    step(&mut b, Event::Looked(vec![]));
    assert_eq!(step(&mut b, Event::Played(Outcome::Done)), vec![]);
    assert_eq!(b.journal.faults.len(), 3);
}

#[test]
fn a_lost_agent_is_restarted_at_the_tick_its_rule_decides() {
    let mut b = running(vec![], rule(RestartMode::Always, 2, 2));
    // Its process is gone already: nothing to kill. Back at 4 + 1 + 2.
    assert_eq!(
        step(&mut b, lost(H0, 4, Some(killed()))),
        vec![Action::Look]
    );
    for t in 5..7 {
        assert_eq!(
            quiet_tick(&mut b, t, vec![])[0],
            tell(LauncherLine::Go(t, vec![]))
        );
    }
    assert_eq!(
        quiet_tick(&mut b, 7, vec![]),
        vec![
            Action::Spawn { agent: H0, from: 7 },
            tell(LauncherLine::Go(7, vec![H0])),
            Action::Look
        ]
    );
    step(
        &mut b,
        Event::Rejoined {
            agent: H0,
            tick: 7,
            recovered: 0,
        },
    );
    // A process still there (stopped, silent) is killed first; the backoff doubles.
    assert_eq!(
        step(&mut b, lost(H0, 9, None)),
        vec![Action::Kill(H0), Action::Look]
    );
    assert_eq!(
        quiet_tick(&mut b, 14, vec![])[0],
        Action::Spawn {
            agent: H0,
            from: 14
        }
    );
    // Its two restarts are used.
    step(&mut b, lost(H0, 20, Some(killed())));
    assert_eq!(
        quiet_tick(&mut b, 40, vec![])[0],
        tell(LauncherLine::Go(40, vec![]))
    );
    assert_eq!(b.journal.restarts, vec![(H0, 7), (H0, 14)]);
    assert_eq!(b.journal.rejoins, vec![(H0, 7, 0)]);
    assert_eq!(b.journal.losses.len(), 3);
}

#[test]
fn restart_policies_decide_by_how_the_process_ended() {
    let cases = [
        (RestartMode::Never, Some(killed()), false),
        (RestartMode::Never, None, false),
        (RestartMode::OnFailure, Some(killed()), true),
        (RestartMode::OnFailure, Some(exit_code(0)), false),
        // Still there, but lost: it stopped answering, a failure.
        (RestartMode::OnFailure, None, true),
        (RestartMode::Always, Some(exit_code(0)), true),
    ];
    for (mode, status, restarted) in cases {
        let mut b = running(vec![], rule(mode, 5, 0));
        step(&mut b, lost(G0, 2, status));
        let first = quiet_tick(&mut b, 3, vec![]).remove(0);
        let spawned = first == Action::Spawn { agent: G0, from: 3 };
        assert_eq!(spawned, restarted, "{mode:?} {status:?}");
    }
}

#[test]
fn a_restarted_agent_that_dies_before_it_joins_is_lost_again() {
    let mut b = running(vec![], rule(RestartMode::Always, 3, 0));
    step(&mut b, lost(H1, 2, Some(killed())));
    assert_eq!(
        quiet_tick(&mut b, 3, vec![])[0],
        Action::Spawn { agent: H1, from: 3 }
    );
    // The world never had this process: the launcher applies the rule itself.
    assert_eq!(
        step(&mut b, Event::Looked(vec![exit(H1, exit_code(1))])),
        vec![tell(LauncherLine::Died(H1, 101))]
    );
    assert_eq!(
        quiet_tick(&mut b, 4, vec![])[0],
        Action::Spawn { agent: H1, from: 4 }
    );
    // A joined process that dies is the world's to report lost.
    step(
        &mut b,
        Event::Rejoined {
            agent: H1,
            tick: 4,
            recovered: 1,
        },
    );
    step(&mut b, Event::Looked(vec![exit(H1, killed())]));
    assert_eq!(
        quiet_tick(&mut b, 5, vec![])[0],
        tell(LauncherLine::Go(5, vec![]))
    );
}

#[test]
fn a_mission_that_lost_every_agent_and_restarts_none_is_stopped() {
    let mut b = running(vec![], Restart::default());
    for a in [H0, H1, G0] {
        step(&mut b, lost(a, 6, Some(killed())));
    }
    let why = "every agent was lost and none will be restarted";
    assert_eq!(
        quiet_tick(&mut b, 7, vec![]),
        vec![tell(LauncherLine::Stop(why.into())), Action::Look]
    );
    assert_eq!(b.stop_reason.as_deref(), Some(why));
    // With agents on other hosts, the world decides.
    let mut b = Launcher::new(vec![H0], vec![], Restart::default(), true);
    step(&mut b, Event::Ready);
    step(&mut b, Event::Started);
    step(&mut b, lost(H0, 1, Some(killed())));
    assert_eq!(
        quiet_tick(&mut b, 2, vec![])[0],
        tell(LauncherLine::Go(2, vec![]))
    );
    assert_eq!(b.stop_reason.as_deref(), None);
}

#[test]
fn a_loss_comes_with_what_the_loop_sees_of_the_process() {
    let line = WorldLine::Lost {
        agent: G0,
        tick: 3,
        how: crate::supervise::DEADLINE.into(),
    };
    let mut asked = None;
    let event = Event::heard(line, |a| {
        asked = Some(a);
        None
    });
    assert_eq!(asked, Some(G0));
    assert_eq!(event, Some(lost_how(G0, 3, crate::supervise::DEADLINE)));
    assert_eq!(
        Event::heard(WorldLine::Tick(4), never),
        Some(Event::Tick(4))
    );
    let block = WorldLine::Block {
        kind: BlockKind::Final,
        len: 3,
    };
    assert_eq!(Event::heard(block, never), None);
}

fn never(_: AgentId) -> Option<ExitStatus> {
    panic!("only a loss asks what the loop sees of a process")
}

fn lost_how(agent: AgentId, tick: u32, how: &str) -> Event {
    Event::Lost {
        agent,
        tick,
        how: how.into(),
        exit: None,
    }
}

#[test]
fn the_world_blocks_are_kept_by_kind() {
    let mut b = book(vec![], Restart::default());
    for (kind, text) in [
        (BlockKind::Partial, "p1"),
        (BlockKind::Snapshot(4), "s4"),
        (BlockKind::Partial, "p2"),
        (BlockKind::Digests, "d"),
        (BlockKind::Timings, "t"),
    ] {
        step(&mut b, Event::Block(kind, text.into()));
    }
    assert_eq!(b.reports.final_report, None);
    assert_eq!(b.reports.partial.as_deref(), Some("p2"));
    assert_eq!(b.reports.snapshots, vec![(4, "s4".to_owned())]);
    assert_eq!(b.reports.digests, "d");
    assert_eq!(b.reports.timings.as_deref(), Some("t"));
}

/// A real mission's report of `ticks` ticks, as the world sends it.
fn report_json(ticks: u32) -> (Params, String) {
    let mut p = Params::paper();
    p.iterations = ticks;
    let report = hgmp_engine::run_inproc(&p).unwrap();
    let json = hgmp_engine::output::to_json(&p, &report);
    (p, json)
}

#[test]
fn the_final_report_is_taken_else_the_last_partial_one() {
    let (p, fin) = report_json(6);
    let (_, partial) = report_json(3);
    let mut b = book(vec![], Restart::default());
    step(&mut b, Event::Block(BlockKind::Partial, partial.clone()));
    step(&mut b, Event::Block(BlockKind::Final, fin.clone()));
    let got = b.finish(&p, "m", exit_code(0)).unwrap();
    assert_eq!(got.report_json, fin, "unsupervised: the world's bytes");
    // A world killed before its final report: the last partial one, which says so.
    let mut b = book(vec![], Restart::default());
    step(&mut b, Event::Block(BlockKind::Partial, partial));
    let got = b.finish(&p, "m", killed()).unwrap();
    let r = hgmp_engine::output::from_json(&got.report_json).unwrap();
    let why = "stopped after 3 ticks: the world process died, signal 9 (SIGKILL)";
    assert_eq!(
        (r.complete, &r.degraded[..]),
        (false, &[why.to_owned()][..])
    );
}

#[test]
fn a_world_that_refused_to_start_is_bad_input_and_its_files_are_not_the_launchers() {
    let b = book(vec![], Restart::default());
    assert!(!b.world_was_ready());
    // Exit code 2 before ready: the name in use, say; the world said why.
    let e = b.finish(&Params::paper(), "m", exit_code(2)).unwrap_err();
    assert!(matches!(e, IpcError::WorldRefused { .. }), "{e}");
    let mut b = book(vec![], Restart::default());
    step(&mut b, Event::Ready);
    assert!(b.world_was_ready(), "a world that said ready had the name");
}

#[test]
fn without_a_report_the_launcher_says_why() {
    let p = Params::paper();
    let mut b = running(vec![], Restart::default());
    for a in [H0, H1, G0] {
        step(&mut b, lost(a, 1, Some(killed())));
    }
    quiet_tick(&mut b, 2, vec![]);
    let e = b.finish(&p, "m", exit_code(1)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "mission m stopped: every agent was lost and none will be restarted"
    );
    let b = book(vec![], Restart::default());
    let e = b.finish(&p, "m", exit_code(1)).unwrap_err();
    assert!(matches!(e, IpcError::WorldFailed { .. }), "{e}");
}

#[test]
fn a_supervised_report_gets_the_faults_the_launcher_played_and_heard() {
    let schedule = vec![
        fault(3, H0, FaultKind::Stop),
        fault(4, H0, FaultKind::Continue),
    ];
    let mut b = running(schedule, rule(RestartMode::Always, 1, 0));
    let t0 = Instant::now();
    let at = |ms| t0 + std::time::Duration::from_millis(ms);
    b.handle(Event::Tick(3), at(0));
    b.handle(Event::Played(Outcome::Done), at(1));
    b.handle(Event::Looked(vec![]), at(1));
    // The world gave up on the stopped agent 24 ms after the fault was played.
    b.handle(lost_how(H0, 3, crate::supervise::DEADLINE), at(25));
    b.handle(Event::Tick(4), at(30));
    b.handle(Event::Played(Outcome::Done), at(30));
    b.handle(Event::Looked(vec![]), at(30));
    let rejoined = Event::Rejoined {
        agent: H0,
        tick: 4,
        recovered: 2,
    };
    b.handle(rejoined, at(40));
    while b.poll_action().is_some() {}
    let (p, fin) = report_json(6);
    let (_, early) = report_json(4);
    b.handle(Event::Block(BlockKind::Final, fin), at(50));
    b.handle(Event::Block(BlockKind::Snapshot(4), early), at(50));
    let got = b.finish(&p, "m", exit_code(0)).unwrap();
    let report = hgmp_engine::output::from_json(&got.report_json).unwrap();
    let f = &report.faults;
    assert_eq!((f.injected, f.detected, f.recovered), (1, 1, 1));
    let kinds: Vec<(&str, bool, &str)> = f
        .events
        .iter()
        .map(|e| (e.kind.as_str(), e.executed, e.note.as_str()))
        .collect();
    // The stop's process was killed at its loss: the continue found nothing stopped.
    assert_eq!(
        kinds,
        vec![
            ("stop", true, ""),
            (
                "continue",
                false,
                "the agent was not stopped (restarted since?)"
            )
        ]
    );
    assert_eq!(f.detections[0].after_ticks, Some(0));
    assert_eq!(f.detections[0].after_ms, Some(24.0));
    assert_eq!(f.detections[0].how, crate::supervise::DEADLINE);
    assert_eq!(f.recoveries[0].how, "restart");
    assert_eq!(f.recoveries[0].tasks_recovered, 2);
    // A snapshot after 4 ticks has what came before tick 4 only.
    let snap = hgmp_engine::output::from_json(&got.snapshots[0].1).unwrap();
    assert_eq!(snap.faults.events.len(), 1);
    assert_eq!(snap.faults.detections.len(), 1);
    assert!(snap.faults.recoveries.is_empty());
}
