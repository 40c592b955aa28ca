//! The world's duties after a tick, run on in-process missions (the world process calls the
//! same `tick` from its serving loop).

use super::*;
use hgmp_model::params::Params;

fn params(iterations: u32) -> Params {
    let mut p = Params::paper();
    p.iterations = iterations;
    p
}

fn run(p: &Params, duties: &mut WorldDuties<Vec<u8>>) -> hgmp_model::metrics::Report {
    hgmp_engine::mission::run_inproc_observed(p, |w| duties.tick(w)).unwrap()
}

#[test]
fn progress_lines_are_at_most_a_hundred_and_end_with_the_last_tick() {
    let p = params(250);
    let mut duties = WorldDuties::new(Reports::Nowhere).with_progress(Some(Vec::new()));
    let report = run(&p, &mut duties);
    let out = String::from_utf8(duties.progress.take().unwrap()).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    // Every 2 ticks (250 / 100), and the last.
    assert_eq!(lines.len(), 125);
    assert!(lines[0].starts_with("progress 2 250 "), "{}", lines[0]);
    let last = Progress {
        tick: 250,
        iterations: 250,
        gathered: report.mission.gathered,
        eta_t: report.mission.eta_t,
    };
    assert_eq!(*lines.last().unwrap(), last.line());
}

#[test]
fn a_short_mission_prints_every_tick() {
    let p = params(7);
    let mut duties = WorldDuties::new(Reports::Nowhere).with_progress(Some(Vec::new()));
    run(&p, &mut duties);
    let out = String::from_utf8(duties.progress.take().unwrap()).unwrap();
    assert_eq!(out.lines().count(), 7);
}

#[test]
fn snapshots_beside_the_json_and_the_partial_report_removed_at_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let p = params(120);
    let mut duties = WorldDuties::new(Reports::Files(json.clone())).with_snapshots_at(vec![7, 120]);
    let report = run(&p, &mut duties);
    // The partial report of tick 100 (the last multiple of SNAPSHOT_EVERY), incomplete.
    let partial =
        hgmp_engine::output::from_json(&std::fs::read_to_string(partial_path(&json)).unwrap())
            .unwrap();
    assert_eq!(partial.mission.ticks, 100);
    assert!(!partial.complete);
    let at7 =
        hgmp_engine::output::from_json(&std::fs::read_to_string(snapshot_path(&json, 7)).unwrap())
            .unwrap();
    assert_eq!(at7.mission.ticks, 7);
    assert!(!at7.complete);
    // The last tick's snapshot is the final report.
    let at120 = std::fs::read_to_string(snapshot_path(&json, 120)).unwrap();
    assert_eq!(at120, hgmp_engine::output::to_json(&p, &report));
    assert!(duties.finish().is_none());
    assert!(!partial_path(&json).exists());
    // No temporary file left behind by the atomic writes.
    let mut names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["r.json.tick-120", "r.json.tick-7"]);
}

#[test]
fn no_reports_asked_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = params(60);
    let cwd_before = std::fs::read_dir(dir.path()).unwrap().count();
    let mut duties = WorldDuties::new(Reports::Nowhere).with_snapshots_at(vec![5]);
    run(&p, &mut duties);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), cwd_before);
}

#[test]
fn a_failing_snapshot_does_not_end_the_mission() {
    let p = params(60);
    let mut duties = WorldDuties::new(Reports::Files(PathBuf::from("/nonexistent-dir/r.json")))
        .with_snapshots_at(vec![5]);
    let report = run(&p, &mut duties);
    assert!(report.complete);
}

#[test]
fn pacing_makes_each_tick_last_at_least_its_time() {
    let p = params(5);
    let mut duties =
        WorldDuties::<Vec<u8>>::new(Reports::Nowhere).with_pace(Some(Duration::from_millis(20)));
    let start = Instant::now();
    run(&p, &mut duties);
    // A lower bound only: five ticks of at least 20 ms each (the first from the pacer's start).
    assert!(start.elapsed() >= Duration::from_millis(100));
}

#[test]
fn the_recorder_sees_every_tick_and_is_handed_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.hgmprec");
    let p = params(30);
    let header = hgmp_record::capture::header(&p, p.agents(), "inproc");
    let writer = hgmp_record::Writer::create(&path, &header).unwrap();
    let mut duties = WorldDuties::new(Reports::Nowhere).with_recorder(Some(Recorder::new(writer)));
    let report = run(&p, &mut duties);
    duties.finish().unwrap().finish(&p, &report).unwrap();
    let rec = hgmp_record::Recording::read_file(&path).unwrap();
    assert_eq!(rec.frames.len(), 30);
}
