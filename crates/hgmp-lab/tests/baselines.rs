//! E8 (`baselines`) on tiny missions: watching a mission changes nothing and its times agree
//! with the report, a faulted mission is `hgmp run`'s with the same `--fault`, shards merge into the bytes of one run, and the cells' keys cannot be
//! `--set`.

use std::path::PathBuf;

use hgmp_lab::experiments::baselines::{ALLOCATORS, Choice};
use hgmp_lab::runner::{self, Faults, Mission, Source};
use hgmp_lab::{Experiment, LabError, Options, SeedRange, Shard};
use std::sync::Arc;

fn paper() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/paper.toml"
    ))
}

const TINY: [&str; 4] = [
    "grid.width=20",
    "grid.height=20",
    "tasks.count=8",
    "mission.iterations=150",
];

fn params(extra: &[&str], seed: u64) -> hgmp_model::params::Params {
    let mut o: Vec<String> = TINY.iter().chain(extra).map(|s| s.to_string()).collect();
    o.push(format!("mission.seed={seed}"));
    hgmp_config::load(&paper(), &o).unwrap()
}

/// The lab's faulted mission plays the plan `hgmp run --transport inproc` makes of the same
/// `--fault` and `--restart` (the config's `plan`), watched or not; its kills are carried out
/// and its agents restarted.
#[test]
fn a_faulted_mission_is_hgmp_runs() {
    let text = "kill random every=50";
    for allocator in ALLOCATORS {
        let o = [format!("allocator={allocator}")];
        let p = params(&[&o[0]], 2);
        let spec = hgmp_config::faults::parse_fault_for(text, &p).unwrap();
        let mut restart = hgmp_config::faults::Restart::default();
        restart.default.mode = hgmp_config::faults::RestartMode::OnFailure;
        let mut overrides: Vec<String> = TINY.iter().map(|s| s.to_string()).collect();
        overrides.extend(o.iter().cloned());
        overrides.push("mission.seed=2".into());
        let mut mission = hgmp_config::load_mission(&paper(), &overrides).unwrap();
        mission.restart = restart.clone();
        let plan = hgmp_config::faults::plan(&mission, &[spec], &p.agents());
        let cli = hgmp_engine::run_inproc_faulted(&p, plan, |_| {}).unwrap();
        let m = Mission {
            cell: 0,
            seed: 2,
            params: Arc::new(p.clone()),
            source: Arc::new(Source {
                config: None,
                overrides: Vec::new(),
            }),
            watch: true,
            faults: Some(Arc::new(Faults {
                texts: vec![text.into()],
                specs: vec![spec],
                policy: "on-failure".into(),
                restart,
            })),
        };
        let ran = runner::inproc(&m).unwrap();
        assert_eq!(ran.report, cli, "{allocator}");
        let unwatched = runner::inproc(&Mission { watch: false, ..m }).unwrap();
        assert_eq!(unwatched.report, cli, "{allocator}");
        let f = &cli.faults;
        assert_eq!(
            (f.injected, f.recovered),
            (2, 2),
            "{allocator}: kills at 50 and 100 of 150 ticks, each restarted"
        );
        assert_ne!(cli, hgmp_engine::run_inproc(&p).unwrap(), "{allocator}");
    }
}

#[test]
fn watching_changes_nothing_and_agrees_with_the_report() {
    for allocator in ALLOCATORS {
        let p = params(&[&format!("allocator={allocator}")], 1);
        let m = Mission {
            cell: 0,
            seed: 1,
            params: Arc::new(p.clone()),
            source: Arc::new(Source {
                config: None,
                overrides: Vec::new(),
            }),
            watch: true,
            faults: None,
        };
        let ran = runner::inproc(&m).unwrap();
        assert_eq!(ran.report, hgmp_engine::run_inproc(&p).unwrap());
        let g = ran.gathers.expect("watched");
        assert_eq!(g.tasks, ran.report.mission.gathered, "{allocator}");
        assert!(g.tasks > 0, "{allocator}");
        assert!(
            0.0 < g.detect_mean && g.detect_mean <= g.spawn_mean,
            "{allocator}: {g:?}"
        );
        assert!(g.detect_median >= 0.0);
        let unwatched = runner::inproc(&Mission { watch: false, ..m }).unwrap();
        assert!(unwatched.gathers.is_none());
    }
}

fn tiny(seeds: u64) -> Options {
    let mut o = Options::new(Some(paper()));
    o.overrides = TINY.map(String::from).to_vec();
    o.cell_seeds = SeedRange::first(seeds).unwrap();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    o.baselines = Choice::new(
        &s(&["hunter-gatherer", "greedy", "central"]),
        &s(&["paper"]),
        &s(&["perfect", "latency-2"]),
        &[],
    )
    .unwrap();
    o
}

#[test]
fn shards_merge_into_the_bytes_of_one_run() {
    let o = tiny(4);
    let whole = hgmp_lab::run(&[Experiment::Baselines], &o, 2, &|_| {}).unwrap();
    let files = whole.files(Experiment::Baselines).unwrap();
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "baselines.csv",
            "baselines.json",
            "baselines.md",
            "baselines-paper.png",
            "baselines-paper.svg"
        ]
    );
    // Both fault schedules ran, each named in its rows.
    let csv = String::from_utf8_lossy(&files[0].1);
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(csv.lines().next().unwrap().contains(",faults,restart,"));
    let killed = rows
        .iter()
        .filter(|l| l.contains(",kill random every=100,on-failure,"))
        .count();
    assert_eq!((rows.len(), killed), (3 * 2 * 2 * 4, 3 * 2 * 4), "{csv}");
    let dir = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for i in 1..=2 {
        let mut s = o.clone();
        s.shard = Some(Shard { index: i, count: 2 });
        let d = dir.path().join(format!("shard{i}"));
        let part = hgmp_lab::run(&[Experiment::Baselines], &s, 1, &|_| {}).unwrap();
        hgmp_lab::write(&d, &part).unwrap();
        dirs.push(d);
    }
    let merged = hgmp_lab::merge(&dirs).unwrap();
    let m = merged.files(Experiment::Baselines).unwrap();
    assert_eq!(m.len(), files.len());
    for (a, b) in files.iter().zip(m) {
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "{} differs after the merge", a.0);
    }
    // Another choice of levels is another run: not merged with these shards.
    let mut other = o.clone();
    other.baselines.networks = vec!["perfect".into()];
    other.shard = Some(Shard { index: 2, count: 2 });
    let d = dir.path().join("other");
    let part = hgmp_lab::run(&[Experiment::Baselines], &other, 1, &|_| {}).unwrap();
    hgmp_lab::write(&d, &part).unwrap();
    assert!(hgmp_lab::merge(&[dirs[0].clone(), d]).is_err());
}

#[test]
fn the_cells_keys_cannot_be_set() {
    for key in [
        "allocator=greedy",
        "comms.loss=0.1",
        "grid.map=maps/rooms.map",
    ] {
        let mut o = tiny(2);
        o.overrides.push(key.into());
        let e = hgmp_lab::run(&[Experiment::Baselines], &o, 1, &|_| {}).unwrap_err();
        assert!(matches!(e, LabError::Conflict { .. }), "{key}: {e}");
    }
}
