//! E7 (`faults`) on tiny missions: shards merge into the bytes of one run (CSV, JSON and
//! figure), a shard writes no figure, every faulted cell is paired with the cell without
//! faults, and shards of another run or a missing shard are refused.

use std::path::PathBuf;

use hgmp_lab::faults::{self, Options};
use hgmp_lab::{SeedRange, Shard};

const TINY: [&str; 4] = [
    "grid.width=20",
    "grid.height=20",
    "tasks.count=8",
    "mission.iterations=150",
];

fn tiny(seeds: u64) -> Options {
    Options {
        config: Some(PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../config/paper.toml"
        ))),
        overrides: TINY.iter().map(|s| s.to_string()).collect(),
        seeds: SeedRange::first(seeds).unwrap(),
        shard: None,
    }
}

fn json(files: &hgmp_lab::Files) -> serde_json::Value {
    let f = files.iter().find(|f| f.0 == "faults.json").unwrap();
    serde_json::from_slice(&f.1).unwrap()
}

/// Run `o` as `count` shards, each written into its own folder under `root`.
fn shards(o: &Options, count: u32, root: &std::path::Path) -> Vec<PathBuf> {
    (1..=count)
        .map(|i| {
            let mut s = o.clone();
            s.shard = Some(Shard { index: i, count });
            let part = faults::run(&s, 1, &|_| {}).unwrap();
            let names: Vec<&str> = part.iter().map(|f| f.0.as_str()).collect();
            assert_eq!(
                names,
                ["faults.csv", "faults.json"],
                "a shard draws no figure"
            );
            assert_eq!(json(&part)["shard"]["index"], i);
            let d = root.join(format!("shard{i}"));
            let r = hgmp_lab::Results {
                faults: part,
                ..Default::default()
            };
            hgmp_lab::write(&d, &r).unwrap();
            d
        })
        .collect()
}

#[test]
fn shards_merge_into_the_bytes_of_one_run() {
    let o = tiny(4);
    let whole = faults::run(&o, 2, &|_| {}).unwrap();
    let names: Vec<&str> = whole.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        ["faults.csv", "faults.json", "faults.png", "faults.svg"]
    );
    let s = json(&whole);
    assert_eq!(s["id"], "E7");
    assert!(s.get("shard").is_none());
    assert_eq!(s["missions"], 37 * 4);
    let st = &s["statistics"];
    assert_eq!(st["cells"].as_array().unwrap().len(), 37);
    // Every faulted cell against cell 0, on eta_t and on the tasks gathered, seed by seed.
    let paired = st["paired"].as_array().unwrap();
    assert_eq!(paired.len(), 36 * 2);
    assert!(
        paired.iter().all(|p| p["n"] == 4 && p["cell"] != 0),
        "{paired:?}"
    );
    let dir = tempfile::tempdir().unwrap();
    let dirs = shards(&o, 3, dir.path());
    let merged = hgmp_lab::merge(&dirs).unwrap();
    assert!(merged.experiments.is_empty() && merged.robustness.is_empty());
    assert_eq!(merged.faults.len(), whole.len());
    for (a, b) in whole.iter().zip(&merged.faults) {
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "{} differs after the merge", a.0);
    }
    // A missing shard, or a shard of another run, is refused with what is wrong.
    let e = hgmp_lab::merge(&dirs[..2]).unwrap_err().to_string();
    assert!(e.contains("shard 3/3 is missing"), "{e}");
    let mut other = o.clone();
    other.overrides.push("tasks.count=9".into());
    let odir = tempfile::tempdir().unwrap();
    let theirs = shards(&other, 3, odir.path());
    let e = hgmp_lab::merge(&[dirs[0].clone(), dirs[1].clone(), theirs[2].clone()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("the settings"), "{e}");
}

#[test]
fn e7_refuses_the_keys_it_sets_and_too_many_shards() {
    for key in ["mission.recovery_window=3", "mission.seed=4"] {
        let mut o = tiny(2);
        o.overrides.push(key.into());
        let e = faults::run(&o, 1, &|_| {}).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains(&key[..key.len() - 2]),
            "{e}"
        );
    }
    let mut o = tiny(2);
    o.shard = Some(Shard { index: 1, count: 3 });
    assert!(faults::run(&o, 1, &|_| {}).unwrap_err().is_input());
}
