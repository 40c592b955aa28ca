//! The launcher's book at the mission's end: the world's blocks kept by kind, the report it
//! takes, and what it says when there is none.

use super::*;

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
    assert_eq!(got.report_json, fin, "the world's bytes");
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
    let mut b = running(vec![], Restart::default());
    for a in [H0, H1, G0] {
        step(&mut b, lost(a, 1, Some(killed())));
    }
    quiet_tick(&mut b, 2, vec![]);
    let e = b.finish(&Params::paper(), "m", exit_code(1)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "mission m stopped: every agent was lost and none will be restarted"
    );
    let b = book(vec![], Restart::default());
    let e = b.finish(&Params::paper(), "m", exit_code(1)).unwrap_err();
    assert!(matches!(e, IpcError::WorldFailed { .. }), "{e}");
}
