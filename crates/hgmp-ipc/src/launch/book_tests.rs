//! The launcher's book without processes or a world: the test tells it what the world said and
//! what the processes did, and reads what it asks for.

use super::*;
use crate::supervise::{BlockKind, Progress, WorldLine};
use hgmp_config::faults::{RestartMode, RestartRule};
use hgmp_model::fault_plan::{Cause, SelfPlayed, Skip};
use hgmp_model::faults::FaultEvent;
use hgmp_model::params::Params;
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
        phase: Cut::Observe,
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

/// A team of two hunters and a gatherer, all started here, playing `schedule`.
fn book(schedule: Vec<FaultEvent>, restart: Restart) -> Launcher {
    let team = vec![H0, H1, G0];
    let plan = FaultPlan::new(&team, schedule, 100, |id| restart.rejoin_rule(id));
    Launcher::new(team, plan, restart, false)
}

/// The start of `agent` for tick `from` with nothing to play itself.
fn spawn(agent: AgentId, from: u32) -> Action {
    Action::Spawn {
        agent,
        from,
        plays: SelfPlayed::default(),
    }
}

/// What the book tells the world the plan did.
fn said(tick: u32, agent: AgentId, cause: Cause, outcome: Result<Change, Skip>) -> Action {
    tell(LauncherLine::Played(Played {
        tick,
        agent,
        cause,
        outcome,
    }))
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
    assert_eq!(
        step(&mut b, Event::Ready),
        vec![
            spawn(H0, 0),
            spawn(H1, 0),
            spawn(G0, 0),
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
        vec![tell(LauncherLine::Died(H1, 101)), spawn(H1, 0)]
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
fn a_fault_is_signalled_at_its_tick_and_the_world_hears_of_it_before_go() {
    let schedule = vec![
        fault(3, H0, FaultKind::Kill),
        fault(3, H1, FaultKind::Stop),
        fault(5, H1, FaultKind::Continue),
        fault(5, G0, FaultKind::Crash),
    ];
    let mut b = running(schedule.clone(), Restart::default());
    assert!(b.supervised());
    assert_eq!(
        quiet_tick(&mut b, 2, vec![]),
        vec![tell(LauncherLine::Go(2, vec![])), Action::Look]
    );
    let play = |agent, signal| Action::Play {
        agent,
        signal: Some(signal),
    };
    assert_eq!(step(&mut b, Event::Tick(3)), vec![play(H0, Signal::Kill)]);
    // One signal at a time, in the plan's order.
    assert_eq!(
        step(&mut b, Event::Played(Outcome::Done)),
        vec![play(H1, Signal::Stop)]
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
            said(
                3,
                H0,
                Cause::Fault(schedule[0]),
                Ok(Change::Lost(Cut::Observe))
            ),
            said(3, H1, Cause::Fault(schedule[1]), Ok(Change::Absent)),
            tell(LauncherLine::Go(3, vec![])),
            Action::Look
        ]
    );
    assert_eq!(
        step(&mut b, Event::Tick(5)),
        vec![play(H1, Signal::Continue)]
    );
    // A crash is the agent's own (told at its start): no signal.
    assert_eq!(
        step(&mut b, Event::Played(Outcome::Done)),
        vec![Action::Look]
    );
    assert_eq!(b.stopped_agents(), vec![]);
    let after = step(&mut b, Event::Looked(vec![]));
    assert_eq!(
        after[1],
        said(
            5,
            G0,
            Cause::Fault(schedule[3]),
            Ok(Change::Lost(Cut::Observe))
        )
    );
    let sent: Vec<(FaultKind, bool)> = b
        .journal
        .delivered
        .iter()
        .map(|d| (d.played.fault().unwrap().kind, d.sent))
        .collect();
    assert_eq!(
        sent,
        vec![
            (FaultKind::Kill, true),
            (FaultKind::Stop, true),
            (FaultKind::Continue, true)
        ]
    );
    assert_eq!(b.journal().timings().len(), 3);
    assert!(b.journal().timings()[0].0 == "fault/kill");
}

#[test]
fn what_the_plan_skips_is_told_and_signals_nothing() {
    let schedule = vec![
        fault(1, H0, FaultKind::Kill),
        fault(2, H0, FaultKind::Kill),
        fault(2, H1, FaultKind::Continue),
        FaultEvent {
            phase: Cut::Move,
            ..fault(2, G0, FaultKind::Kill)
        },
    ];
    let mut b = running(schedule.clone(), Restart::default());
    step(&mut b, Event::Tick(1));
    step(&mut b, Event::Played(Outcome::NotRunning));
    step(&mut b, Event::Looked(vec![]));
    // The kill of a lost agent, the continue of one not stopped, a kill within the tick (the
    // world's to make): no signal.
    assert_eq!(step(&mut b, Event::Tick(2)), vec![Action::Look]);
    assert_eq!(
        step(&mut b, Event::Looked(vec![])),
        vec![
            said(2, H0, Cause::Fault(schedule[1]), Err(Skip::Lost)),
            said(2, H1, Cause::Fault(schedule[2]), Err(Skip::NotStopped)),
            said(
                2,
                G0,
                Cause::Fault(schedule[3]),
                Ok(Change::Lost(Cut::Move))
            ),
            tell(LauncherLine::Go(2, vec![])),
            Action::Look
        ]
    );
    // A signal not sent is noted; the model has the fault anyway.
    assert_eq!(b.journal.delivered.len(), 1);
    assert!(!b.journal.delivered[0].sent);
    assert!(b.journal().timings().is_empty());
    // An answer to no fault changes nothing.
    assert_eq!(step(&mut b, Event::Played(Outcome::Done)), vec![]);
}

#[test]
fn a_stopped_agent_that_crashes_is_killed() {
    let schedule = vec![
        fault(1, G0, FaultKind::Stop),
        fault(4, G0, FaultKind::Crash),
    ];
    let mut b = running(schedule, Restart::default());
    step(&mut b, Event::Tick(1));
    step(&mut b, Event::Played(Outcome::Done));
    step(&mut b, Event::Looked(vec![]));
    assert_eq!(
        step(&mut b, Event::Tick(4)),
        vec![Action::Play {
            agent: G0,
            signal: Some(Signal::Kill)
        }]
    );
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
            Action::Kill(H0),
            spawn(H0, 7),
            said(7, H0, Cause::Restart, Ok(Change::Rejoined)),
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
    assert_eq!(quiet_tick(&mut b, 14, vec![])[1], spawn(H0, 14));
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
        let spawned = quiet_tick(&mut b, 3, vec![]).contains(&spawn(G0, 3));
        assert_eq!(spawned, restarted, "{mode:?} {status:?}");
    }
}

#[test]
fn a_restarted_agent_that_dies_before_it_joins_is_lost_again() {
    let mut b = running(vec![], rule(RestartMode::Always, 3, 0));
    step(&mut b, lost(H1, 2, Some(killed())));
    assert_eq!(quiet_tick(&mut b, 3, vec![])[1], spawn(H1, 3));
    // The world never had this process: the launcher applies the rule itself.
    assert_eq!(
        step(&mut b, Event::Looked(vec![exit(H1, exit_code(1))])),
        vec![tell(LauncherLine::Died(H1, 101))]
    );
    assert_eq!(quiet_tick(&mut b, 4, vec![])[1], spawn(H1, 4));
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
    // Lost by plan alone, the team plays on to the end, as in-process.
    let schedule: Vec<_> = [H0, H1, G0]
        .into_iter()
        .map(|a| fault(3, a, FaultKind::Kill))
        .collect();
    let mut b = running(schedule, Restart::default());
    assert_eq!(step(&mut b, Event::Tick(3)).len(), 1);
    step(&mut b, Event::Played(Outcome::Done));
    step(&mut b, Event::Played(Outcome::Done));
    step(&mut b, Event::Played(Outcome::Done));
    let exits = vec![exit(H0, killed()), exit(H1, killed()), exit(G0, killed())];
    let after = step(&mut b, Event::Looked(exits));
    assert!(
        after.contains(&tell(LauncherLine::Go(3, vec![]))),
        "{after:?}"
    );
    assert_eq!(b.stop_reason, None);
    assert_eq!(
        quiet_tick(&mut b, 4, vec![])[0],
        tell(LauncherLine::Go(4, vec![]))
    );
    // With agents on other hosts, the world decides.
    let plan = FaultPlan::new(&[H0], vec![], 100, |_| Default::default());
    let mut b = Launcher::new(vec![H0], plan, Restart::default(), true);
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

/// The world's blocks and the end of the mission.
#[path = "book_end_tests.rs"]
mod end;
