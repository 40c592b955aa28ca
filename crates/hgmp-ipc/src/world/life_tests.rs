//! The world's life without ports or processes: the steps it asks for in each stage, and the
//! report it concludes from a real in-process model and the books the test gives.

use super::*;
use hgmp_model::params::Params;

fn steps(life: &mut Life) -> Vec<Step> {
    std::iter::from_fn(|| life.poll_step()).collect()
}

/// A model that ran `ticks` ticks in-process.
fn world_after(ticks: u32) -> (World, Report) {
    let mut p = Params::paper();
    p.iterations = ticks;
    let mut world = World::new(&p).unwrap();
    let mut transport = hgmp_engine::inproc::InProc::new(&world);
    let report = hgmp_engine::run(&mut world, &mut transport, |_| {}).unwrap();
    (world, report)
}

fn stopped() -> IpcError {
    IpcError::Stopped("interrupted by a signal".into())
}

#[test]
fn a_launched_world_says_ready_and_started_and_runs_to_its_end() {
    let mut life = Life::new(true);
    assert_eq!(
        steps(&mut life),
        vec![Step::Say(WorldLine::Ready), Step::AwaitJoins]
    );
    life.handle(Event::Joined(Ok(())));
    assert_eq!(
        steps(&mut life),
        vec![
            Step::Mark("joined"),
            Step::Say(WorldLine::Started),
            Step::Start
        ]
    );
    life.handle(Event::Started(Ok(())));
    assert_eq!(steps(&mut life), vec![Step::Run]);
    let (mut world, report) = world_after(5);
    life.handle(Event::Ran {
        result: Ok(Box::new(report.clone())),
        tick: 5,
    });
    assert_eq!(steps(&mut life), vec![Step::Leave { unreported: false }]);
    let ended = life.conclude(&mut world, &Books::default()).unwrap();
    assert!(ended.failure.is_none());
    assert_eq!(ended.report, report, "nothing lost, nothing degraded");
}

/// A hostile sender goes on after the mission's last tick: what the world refused while it
/// let the agents go is in the report's count as in its `degraded` line.
#[test]
fn refusals_after_the_engines_count_are_in_the_report_and_its_line_alike() {
    let mut life = Life::new(false);
    steps(&mut life);
    life.handle(Event::Joined(Ok(())));
    life.handle(Event::Started(Ok(())));
    steps(&mut life);
    let (mut world, mut report) = world_after(5);
    // The engine counted 40 refusals by the bridge at the end of tick 5; 7 more came after.
    report.mission.invalid_messages += 40;
    life.handle(Event::Ran {
        result: Ok(Box::new(report)),
        tick: 5,
    });
    let books = Books {
        refused: super::super::Refused {
            bridge: 47,
            ..Default::default()
        },
        refused_in_report: 40,
        ..Books::default()
    };
    let r = life.conclude(&mut world, &books).unwrap().report;
    assert_eq!(r.mission.invalid_messages, 47);
    assert_eq!(
        r.degraded,
        vec![
            "47 invalid messages were refused: 47 refused by the bridge to other hosts".to_owned()
        ]
    );
}

#[test]
fn a_world_started_by_hand_says_nothing() {
    let mut life = Life::new(false);
    assert_eq!(steps(&mut life), vec![Step::AwaitJoins]);
    life.handle(Event::Joined(Ok(())));
    assert_eq!(steps(&mut life), vec![Step::Mark("joined"), Step::Start]);
}

#[test]
fn a_failed_join_tells_the_agents_to_leave_and_gives_no_report() {
    let mut life = Life::new(true);
    steps(&mut life);
    let timeout = IpcError::JoinTimeout {
        timeout_ms: 10,
        missing: "gatherer:0".into(),
    };
    life.handle(Event::Joined(Err(timeout)));
    assert_eq!(
        steps(&mut life),
        vec![Step::Abort { tick: 0 }, Step::Leave { unreported: true }]
    );
    let mut world = World::new(&Params::paper()).unwrap();
    let e = life.conclude(&mut world, &Books::default()).unwrap_err();
    assert!(matches!(e, IpcError::JoinTimeout { .. }), "{e}");
}

#[test]
fn a_failed_start_is_a_failed_join() {
    let mut life = Life::new(false);
    steps(&mut life);
    life.handle(Event::Joined(Ok(())));
    steps(&mut life);
    life.handle(Event::Started(Err(stopped())));
    assert_eq!(
        steps(&mut life),
        vec![Step::Abort { tick: 0 }, Step::Leave { unreported: true }]
    );
}

#[test]
fn an_interrupted_run_gives_the_report_so_far_marked_incomplete() {
    let mut life = Life::new(false);
    steps(&mut life);
    life.handle(Event::Joined(Ok(())));
    life.handle(Event::Started(Ok(())));
    steps(&mut life);
    life.handle(Event::Ran {
        result: Err(stopped()),
        tick: 4,
    });
    assert_eq!(
        steps(&mut life),
        vec![Step::Abort { tick: 4 }, Step::Leave { unreported: true }]
    );
    let (mut world, _) = world_after(4);
    let loss = Loss {
        agent: AgentId::gatherer(0),
        tick: 3,
        why: "its process exited",
        how: crate::supervise::EXITED,
    };
    let books = Books {
        // The loss the model did not hear of before the run ended.
        unreported: vec![(AgentId::gatherer(0), hgmp_model::world::Noticed::Exited)],
        losses: vec![loss],
        ..Books::default()
    };
    let ended = life.conclude(&mut world, &books).unwrap();
    assert!(matches!(ended.failure, Some(IpcError::Stopped(_))));
    let r = &ended.report;
    assert!(!r.complete);
    assert_eq!(r.mission.agents_lost, 1);
    assert_eq!(r.faults.detected, 1);
    assert_eq!(r.faults.detections[0].how, crate::supervise::EXITED);
    assert_eq!(
        r.degraded,
        vec![
            "stopped after 4 ticks: interrupted by a signal".to_owned(),
            "gatherer:0 lost in tick 3: its process exited; not back".to_owned()
        ]
    );
}

#[test]
fn answers_out_of_turn_are_ignored() {
    let mut life = Life::new(false);
    steps(&mut life);
    life.handle(Event::Started(Ok(())));
    life.handle(Event::Ran {
        result: Err(stopped()),
        tick: 3,
    });
    assert_eq!(steps(&mut life), vec![]);
    let (mut world, _) = world_after(2);
    assert!(life.conclude(&mut world, &Books::default()).is_err());
}
