//! Recordings written by the hgmp before the configuration's table (format 2, in
//! `tests/fixtures/`): they read, their configuration is the one their overrides give today,
//! they verify by re-simulation, and while format 2 is the format written, a recording of the
//! same mission made now has the same bytes. A recording older than format 5 on a perfect
//! network has no message counts in its report, and is compared without them.

use std::path::{Path, PathBuf};

use hgmp_model::world::World;
use hgmp_record::capture::{Recorder, header};
use hgmp_record::{FORMAT_VERSION, Recording, Writer};

/// Each fixture's name and the overrides (on an empty config in `config/`) it was made with.
const FIXTURES: &[(&str, &[&str])] = &[
    (
        "small",
        &[
            "grid.width=24",
            "grid.height=20",
            "tasks.count=8",
            "mission.iterations=40",
            "mission.seed=3",
        ],
    ),
    (
        "lossy-obstacles",
        &[
            "grid.width=30",
            "grid.height=24",
            "grid.obstacles=0.15",
            "tasks.count=10",
            "mission.iterations=40",
            "mission.seed=5",
            "comms.latency_to_hunter=1",
            "comms.latency_to_gatherer=2",
            "comms.loss=0.1",
            "comms.range=12.5",
            "comms.board=in_range",
            "comms.timeout=4",
            "gatherer.ordering=greedy",
            "gatherer.queue=12",
            "auction.price=first",
            "bargain.order=generous_first",
            "hunter.frontier=coordinated",
            "gatherer.idle=toward_board",
            "gatherer.cost_model=cumulative",
            "agents.start=random",
            "mission.perpetual=false",
        ],
    ),
    (
        "maze-map",
        &[
            "grid.map=maps/maze.map",
            "grid.connectivity=8",
            "tasks.count=10",
            "mission.iterations=30",
            "mission.seed=11",
            "agents.speed.hunter=2",
            "reward.extra=100.5",
            "hunter.alpha=0.4",
            "cost.rho_hunter=0.5",
            "mission.recovery_window=7",
            "map.forget_after=20",
        ],
    ),
    (
        "single-type",
        &[
            "scheme=single-type",
            "agents.generalists=5",
            "grid.width=20",
            "grid.height=20",
            "tasks.count=6",
            "mission.iterations=30",
            "mission.seed=2",
        ],
    ),
];

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config")
}

/// The recording of the mission of `p` as `hgmp run --transport inproc --record` writes it.
fn record(p: &hgmp_model::params::Params) -> Vec<u8> {
    let world = World::new(p).expect("a world");
    let w = Writer::new(Vec::new(), &header(p, world.agents(), "inproc")).expect("a header");
    let mut rec = Recorder::new(w);
    let report = hgmp_engine::run_inproc_observed(p, |w| rec.tick(w)).expect("a mission");
    rec.finish(p, &report).expect("the end")
}

#[test]
fn recordings_of_format_2_read_verify_and_are_written_alike() {
    for (name, overrides) in FIXTURES {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/v2-{name}.hgr"));
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let rec = Recording::read(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(rec.header.format_version, 2, "{name}");
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let p = hgmp_config::parse("", &config_dir(), &overrides).expect("the fixture's config");
        assert_eq!(
            rec.params, p,
            "{name}: the header gives back the configuration"
        );
        assert!(rec.end.is_some() && rec.cut_short.is_none(), "{name}");
        let v = hgmp_record::replay::verify(&rec).expect("a replay");
        assert!(v.ok() && v.report_matches == Some(true), "{name}: {v:?}");
        if FORMAT_VERSION == 2 {
            assert!(record(&p) == bytes, "{name}: format 2 is written as before");
        }
    }
}

/// The report of a format-4 recording on a perfect network, as it was written then (without
/// `mission.comms`), matches its re-simulation; in format 5 it must have the counts.
#[test]
fn a_perfect_network_report_before_format_5_is_compared_without_its_counts() {
    let overrides: Vec<String> = FIXTURES[0].1.iter().map(|s| s.to_string()).collect();
    let p = hgmp_config::parse("", &config_dir(), &overrides).expect("the config");
    let rec = Recording::read(&record(&p)).expect("a recording");
    let end = rec.end.as_ref().expect("an end record");
    let mut report = hgmp_engine::output::from_json(&end.report_json).expect("a report");
    assert!(report.mission.comms.is_some_and(|c| c.total.sent > 0));
    report.mission.comms = None;
    let mut old = rec.clone();
    old.header.format_version = 4;
    old.end.as_mut().unwrap().report_json = hgmp_engine::output::to_json(&p, &report);
    let verified = |r: &Recording| hgmp_record::replay::verify(r).expect("a replay");
    assert_eq!(verified(&old).report_matches, Some(true));
    let mut new = old.clone();
    new.header.format_version = FORMAT_VERSION;
    assert_eq!(verified(&new).report_matches, Some(false));
    assert_eq!(verified(&rec).report_matches, Some(true));
}
