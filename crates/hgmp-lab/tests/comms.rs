//! E6 end to end on tiny missions: the cells of both grids, the documented statistics, its
//! figures, and shards merged into the bytes of one run.

use std::path::PathBuf;

use hgmp_lab::experiments::comms::Grid;
use hgmp_lab::figures::{SIZE, names};
use hgmp_lab::{Experiment, Options, SeedRange, Shard};

fn tiny(seeds: u64) -> Options {
    let mut o = Options::new(Some(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/paper.toml"
    ))));
    o.overrides = [
        "grid.width=16",
        "grid.height=16",
        "tasks.count=6",
        "mission.iterations=60",
    ]
    .map(String::from)
    .to_vec();
    o.cell_seeds = SeedRange::first(seeds).unwrap();
    o
}

fn summary(r: &hgmp_lab::Results) -> serde_json::Value {
    let files = r.files(Experiment::Comms).unwrap();
    serde_json::from_slice(&files.iter().find(|f| f.0 == "comms.json").unwrap().1).unwrap()
}

#[test]
fn the_cross_is_part_of_the_full_grid_and_shards_merge() {
    let o = tiny(3);
    let cross = hgmp_lab::run(&[Experiment::Comms], &o, 2, &|_| {}).unwrap();
    let mut f = o.clone();
    f.grid = Grid::Full;
    let full = hgmp_lab::run(&[Experiment::Comms], &f, 2, &|_| {}).unwrap();
    let (c, g) = (summary(&cross), summary(&full));
    assert_eq!(c["settings"]["grid"], "cross");
    assert_eq!(g["settings"]["grid"], "full");
    let (cc, gc) = (
        c["statistics"]["cells"].as_array().unwrap(),
        g["statistics"]["cells"].as_array().unwrap(),
    );
    assert_eq!((cc.len(), gc.len()), (28, 100));
    // The same (latency, loss, range) cell has the same numbers in both grids.
    for cell in cc {
        let key =
            |x: &serde_json::Value| (x["latency"].clone(), x["loss"].clone(), x["range"].clone());
        let other = gc
            .iter()
            .find(|x| key(x) == key(cell))
            .expect("in the full grid");
        assert_eq!(cell, other);
        assert_eq!(cell["missions"], 3);
    }
    // The cells reach the model: only a lossy network loses messages, only a limited range
    // leaves some out of range, and the perfect network has no conversation timing out.
    let sum = |pick: &dyn Fn(&serde_json::Value) -> bool, field: &str| -> f64 {
        cc.iter()
            .filter(|c| pick(c))
            .map(|c| c[field].as_f64().unwrap())
            .sum()
    };
    let perfect =
        |c: &serde_json::Value| c["latency"] == 0 && c["loss"] == 0.0 && c["range"].is_null();
    assert_eq!(
        sum(&perfect, "timeouts") + sum(&perfect, "messages_lost"),
        0.0
    );
    assert!(sum(&|c| c["loss"] == 0.4, "messages_lost") > 0.0);
    assert_eq!(sum(&|c| c["loss"] == 0.0, "messages_lost"), 0.0);
    assert!(sum(&|c| c["range"] == 10.0, "messages_out_of_range") > 0.0);
    assert_eq!(sum(&|c| c["range"].is_null(), "messages_out_of_range"), 0.0);
    for half in ["half_latency", "half_loss"] {
        let h = &c["statistics"][half];
        assert!(h.get("at").is_some(), "{half}: {h}");
        assert_eq!(h["bootstrap"]["resamples"], 1000);
        assert_eq!(h["grid"].as_array().unwrap().len(), 5);
    }
    // The figures, at the documented size.
    let files = cross.files(Experiment::Comms).unwrap();
    for name in names(Experiment::Comms) {
        let png = &files
            .iter()
            .find(|f| f.0 == format!("{name}.png"))
            .unwrap()
            .1;
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((w, h), SIZE, "{name}.png");
        let svg = &files
            .iter()
            .find(|f| f.0 == format!("{name}.svg"))
            .unwrap()
            .1;
        assert!(String::from_utf8_lossy(svg).contains("E6: "), "{name}.svg");
    }
    // Three shards merge into the bytes of the whole run.
    let dir = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for i in 1..=3 {
        let mut s = o.clone();
        s.shard = Some(Shard { index: i, count: 3 });
        let d = dir.path().join(format!("s{i}"));
        hgmp_lab::write(
            &d,
            &hgmp_lab::run(&[Experiment::Comms], &s, 1, &|_| {}).unwrap(),
        )
        .unwrap();
        dirs.push(d);
    }
    let merged = hgmp_lab::merge(&dirs).unwrap();
    let (a, b) = (
        cross.files(Experiment::Comms).unwrap(),
        merged.files(Experiment::Comms).unwrap(),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!(x.0 == y.0 && x.1 == y.1, "{} differs after the merge", x.0);
    }
}

#[test]
fn e6_keys_are_its_own() {
    let mut o = tiny(2);
    o.overrides.push("comms.latency_to_hunter=3".into());
    let err = hgmp_lab::run(&[Experiment::Comms], &o, 1, &|_| {}).unwrap_err();
    assert!(
        err.to_string().contains("conflicts with experiment comms"),
        "{err}"
    );
    // Keys it does not vary are the user's, e.g. the timeout.
    let mut o = tiny(2);
    o.overrides.push("comms.timeout=5".into());
    assert!(hgmp_lab::run(&[Experiment::Comms], &o, 1, &|_| {}).is_ok());
}
