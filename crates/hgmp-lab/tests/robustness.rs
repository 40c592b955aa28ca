//! `robustness` end to end on tiny missions: its matrix agrees with report.md for the config as
//! given, shards merge into the bytes of one run, and bad variants are refused before running.

use std::path::PathBuf;

use hgmp_lab::table::Table;
use hgmp_lab::{Experiment, Files, LabError, Options, SeedRange, Shard};

/// Missions of 10 ticks on a 12x12 grid: the sweeps' 441 cells stay cheap.
fn tiny() -> Options {
    let mut o = Options::new(Some(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/paper.toml"
    ))));
    o.overrides = [
        "grid.width=12",
        "grid.height=12",
        "tasks.count=4",
        "mission.iterations=10",
    ]
    .map(String::from)
    .to_vec();
    o.seeds = SeedRange::first(2).unwrap();
    o.cell_seeds = SeedRange::first(2).unwrap();
    o
}

fn only(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| n.to_string()).collect()
}

fn robustness(o: &Options, variants: &[String]) -> Result<Files, LabError> {
    hgmp_lab::robustness::run(o, variants, 2, &|_| {}, &hgmp_lab::runner::inproc)
}

fn file<'a>(files: &'a Files, name: &str) -> &'a [u8] {
    &files
        .iter()
        .find(|f| f.0 == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

#[test]
fn the_config_as_given_gives_report_md_verdicts_and_shards_merge() {
    let o = tiny();
    let variants = only(&["as-given", "hunter.frontier=coordinated"]);
    let whole = robustness(&o, &variants).unwrap();
    // The as-given column is report.md's verdicts, claim by claim.
    let all = hgmp_lab::run(&Experiment::ALL, &o, 2, &|_| {}).unwrap();
    let report = all.report.unwrap();
    let claims = report.split("## Claims").nth(1).unwrap();
    let verdicts: Vec<String> = claims
        .lines()
        .filter(|l| l.starts_with("| E"))
        .map(|l| {
            let v = l.trim_end_matches(" |").rsplit(" | ").next().unwrap();
            v.trim_start_matches("**")
                .split([' ', '*'])
                .next()
                .unwrap()
                .to_owned()
        })
        .collect();
    let csv = String::from_utf8(file(&whole, "robustness.csv").to_vec()).unwrap();
    let t = Table::from_csv("robustness", &csv, 0).unwrap();
    let (variant, reproduced) = (
        t.column("variant").unwrap(),
        t.column("reproduced").unwrap(),
    );
    let as_given: Vec<String> = t
        .rows
        .iter()
        .filter(|r| r[variant] == "as-given")
        .map(|r| r[reproduced].clone())
        .collect();
    assert_eq!(as_given.len(), 14);
    assert_eq!(as_given, verdicts, "{report}");
    // Each variant's experiments are the same bytes as a run of them with its overrides.
    let mut v = o.clone();
    v.overrides.push("hunter.frontier=coordinated".into());
    let queue = hgmp_lab::run(&[Experiment::Queue], &v, 2, &|_| {}).unwrap();
    let queue = queue.files(Experiment::Queue).unwrap();
    let csv = &queue.iter().find(|f| f.0 == "queue.csv").unwrap().1;
    assert!(
        file(&whole, "robustness/hunter.frontier=coordinated/queue.csv") == &csv[..],
        "the variant's queue.csv differs from a run with its override"
    );

    // Two shards, written and merged: the same files.
    let dir = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for i in [2, 1] {
        let mut s = o.clone();
        s.shard = Some(Shard { index: i, count: 2 });
        let files = robustness(&s, &variants).unwrap();
        assert!(files.iter().all(|f| f.0 != "robustness.md"));
        let d = dir.path().join(format!("shard{i}"));
        let results = hgmp_lab::Results {
            robustness: files,
            ..Default::default()
        };
        hgmp_lab::write(&d, &results).unwrap();
        dirs.push(d);
    }
    let merged = hgmp_lab::merge(&dirs).unwrap();
    assert!(merged.experiments.is_empty());
    assert_eq!(merged.robustness.len(), whole.len());
    for (a, b) in whole.iter().zip(&merged.robustness) {
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "{} differs after the merge", a.0);
    }
    let err = hgmp_lab::merge(&dirs[..1]).unwrap_err();
    assert!(err.to_string().contains("is missing"), "{err}");
}

#[test]
fn bad_variants_and_conflicts_are_refused() {
    let o = tiny();
    let err = robustness(&o, &only(&["as-given", "no-such"])).unwrap_err();
    assert!(
        err.is_input() && err.to_string().contains("no-such"),
        "{err}"
    );
    let mut c = o.clone();
    c.overrides.push("comms.loss=0.2".into());
    let err = robustness(&c, &[]).unwrap_err();
    assert!(matches!(err, LabError::Conflict { .. }), "{err}");
}
