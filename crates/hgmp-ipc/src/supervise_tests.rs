//! The launcher-world protocol: every line of both directions written and read back, the
//! blocks' kinds, and the world's side waiting for its `go`.

use super::*;

#[test]
fn world_lines_round_trip() {
    for l in [
        WorldLine::Ready,
        WorldLine::Started,
        WorldLine::Tick(7),
        WorldLine::Lost {
            agent: AgentId::gatherer(1),
            tick: 9,
            how: DEAD_NODE.into(),
        },
        WorldLine::Rejoined {
            agent: AgentId::hunter(3),
            tick: 11,
            recovered: 2,
        },
        WorldLine::Block {
            kind: BlockKind::Final,
            len: 12,
        },
        WorldLine::Block {
            kind: BlockKind::Digests,
            len: 0,
        },
        WorldLine::Progress(Progress {
            tick: 4,
            iterations: 1000,
            gathered: 3,
            eta_t: 0.125,
        }),
    ] {
        assert_eq!(WorldLine::parse(&l.line()), Some(l));
    }
    assert_eq!(parse_agent("robot:1"), None);
    assert_eq!(parse_agent("hunter:x"), None);
    assert_eq!(WorldLine::parse("progress 1 2 3"), None);
    assert_eq!(WorldLine::parse("a world's log line"), None);
}

#[test]
fn every_block_kind_has_one_spelling() {
    let kinds = [
        (BlockKind::Final, "report final 5"),
        (BlockKind::Partial, "report partial 5"),
        (BlockKind::Snapshot(40), "report tick-40 5"),
        (BlockKind::Timings, "report timings 5"),
        (BlockKind::Digests, "digests 5"),
    ];
    for (kind, text) in kinds {
        let line = WorldLine::Block { kind, len: 5 };
        assert_eq!(line.line(), text);
        assert_eq!(WorldLine::parse(text), Some(line));
    }
    for bad in [
        "report tick-x 5",
        "report tick- 5",
        "report other 5",
        "report final x",
    ] {
        assert_eq!(WorldLine::parse(bad), None, "{bad}");
    }
}

#[test]
fn launcher_lines_round_trip() {
    for l in [
        LauncherLine::Go(5, vec![]),
        LauncherLine::Go(6, vec![AgentId::gatherer(0), AgentId::hunter(2)]),
        LauncherLine::Died(AgentId::hunter(1), 42),
        LauncherLine::Stop("every agent was lost".into()),
    ] {
        assert_eq!(LauncherLine::parse(&format!("{}\n", l.line())), Some(l));
    }
    // A reason of several lines stays one line.
    let stop = LauncherLine::Stop("a\nb".into());
    assert_eq!(stop.line(), "stop a b");
    for bad in [
        "go",
        "go x",
        "go 5 robot:1",
        "died robot:1 4",
        "died hunter:1",
        "",
    ] {
        assert_eq!(LauncherLine::parse(bad), None, "{bad:?}");
    }
}

#[test]
fn what_the_plan_played_comes_with_the_go() {
    let g = AgentId::gatherer(1);
    let kill = FaultEvent {
        tick: 7,
        agent: g,
        kind: FaultKind::Kill,
        duration: None,
        phase: Cut::Move,
    };
    let stop = FaultEvent {
        kind: FaultKind::Stop,
        duration: Some(30),
        phase: Cut::Observe,
        ..kill
    };
    let played = [
        Played {
            tick: 7,
            agent: g,
            cause: Cause::Fault(kill),
            outcome: Ok(Change::Lost(Cut::Move)),
        },
        Played {
            tick: 7,
            agent: g,
            cause: Cause::Fault(stop),
            outcome: Err(Skip::Lost),
        },
        Played {
            tick: 7,
            agent: AgentId::hunter(0),
            cause: Cause::Restart,
            outcome: Ok(Change::Rejoined),
        },
        Played {
            tick: 7,
            agent: AgentId::hunter(2),
            cause: Cause::AbsenceOver,
            outcome: Ok(Change::Back),
        },
    ];
    let mut input = String::new();
    for p in played {
        let line = LauncherLine::Played(p);
        assert_eq!(LauncherLine::parse(&line.line()), Some(line.clone()));
        input.push_str(&format!("{}\n", line.line()));
    }
    assert_eq!(
        LauncherLine::Played(played[0]).line(),
        "played 7 gatherer:1 fault:kill:-:move lost:move"
    );
    for bad in [
        "played 7 gatherer:1 fault:kill:-:later lost:move",
        "played 7 gatherer:1 fault:kill lost:move",
        "played 7 gatherer:1 restart skip:maybe",
        "played 7 gatherer:1 restart rejoined more",
    ] {
        assert_eq!(LauncherLine::parse(bad), None, "{bad}");
    }
    input.push_str("go 7 hunter:0\n");
    let mut s = over(&input, true);
    let begun = s.begin(7, || false).unwrap();
    assert_eq!(begun.played, played.to_vec());
    assert_eq!(begun.restarted, vec![AgentId::hunter(0)]);
}

fn over(text: &str, per_tick: bool) -> Supervisor {
    Supervisor::over(std::io::Cursor::new(text.as_bytes().to_vec()), per_tick)
}

#[test]
fn the_world_waits_for_its_go() {
    let input = format!(
        "{}\n",
        LauncherLine::Go(5, vec![AgentId::gatherer(0)]).line()
    );
    let mut s = over(&input, true);
    assert_eq!(
        s.begin(5, || false).unwrap().restarted,
        vec![AgentId::gatherer(0)]
    );
    // Input closed: an error, not a hang.
    let e = s.begin(6, || false).unwrap_err().to_string();
    assert!(e.contains("the launcher is gone"), "{e}");
    let mut s = over("go 4\n", true);
    let e = s.begin(5, || false).unwrap_err();
    assert_eq!(e, Stop::WrongGo { go: 4, tick: 5 });
    assert_eq!(e.to_string(), "the launcher answered go 4 to tick 5");
}

#[test]
fn deaths_and_stops_come_at_any_time() {
    let input = format!(
        "{}\n{}\n{}\n",
        LauncherLine::Died(AgentId::hunter(1), 42).line(),
        LauncherLine::Go(0, vec![]).line(),
        LauncherLine::Stop("every agent was lost".into()).line()
    );
    let mut s = over(&input, true);
    assert_eq!(s.begin(0, || false).unwrap(), Begun::default());
    assert_eq!(s.take_died(), vec![(AgentId::hunter(1), 42)]);
    let end = std::time::Instant::now() + Duration::from_secs(5);
    while s.ended().is_none() && std::time::Instant::now() < end {
        std::thread::sleep(Duration::from_millis(1));
    }
    let why = s.ended().unwrap();
    assert_eq!(why, Stop::ByLauncher("every agent was lost".into()));
    assert_eq!(
        why.to_string(),
        "stopped by the launcher: every agent was lost"
    );
    assert!(s.begin(1, || false).is_err());
    assert_eq!(
        parse_from_launcher("died robot:1 4\n"),
        FromLauncher::Bad("died robot:1 4".into())
    );
}
