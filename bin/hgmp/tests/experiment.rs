//! `hgmp experiment` as a user meets it: files written, shards merged into the bytes of one run
//! with any number of threads (E4, E6 and the robustness matrix), and exit code 2 for bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hgmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hgmp"))
        .args(args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
        .output()
        .expect("the hgmp binary runs")
}

/// Short missions of the paper's config: every test here stays quick.
const SHORT: [&str; 8] = [
    "--config",
    "config/paper.toml",
    "--set",
    "mission.iterations=100",
    "--set",
    "grid.width=30",
    "--set",
    "grid.height=30",
];

fn experiment(extra: &[&str], out: &Path) -> Output {
    let mut args = vec!["experiment"];
    args.extend(extra);
    args.extend(SHORT);
    args.extend(["-q", "--out", out.to_str().unwrap()]);
    hgmp(&args)
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

#[test]
fn shards_merge_into_the_files_of_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |name: &str| -> PathBuf { tmp.path().join(name) };
    ok(&experiment(
        &["queue", "--missions", "4", "--jobs", "1"],
        &d("one"),
    ));
    ok(&experiment(
        &["queue", "--seeds", "0..4", "--jobs", "2"],
        &d("two"),
    ));
    for i in ["1/2", "2/2"] {
        let dir = d(&format!("shard{}", &i[..1]));
        ok(&experiment(
            &["queue", "--missions", "4", "--shard", i],
            &dir,
        ));
    }
    let merged = d("merged");
    ok(&hgmp(&[
        "experiment",
        "merge",
        d("shard1").to_str().unwrap(),
        d("shard2").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]));
    for name in ["queue.csv", "queue-convergence.csv", "queue.json"] {
        let one = read(&d("one"), name);
        assert!(
            one == read(&d("two"), name),
            "{name}: --jobs 1 and 2 differ"
        );
        assert!(one == read(&merged, name), "{name}: the merge differs");
    }
}

#[test]
fn bad_input_exits_with_code_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (args, says) in [
        (&["fairnes"][..], "unknown experiment `fairnes`"),
        (&["fairness", "--shard", "0/2"], "shard `0/2`"),
        (
            &["fairness", "--shard", "1/5", "--missions", "3"],
            "shard `1/5`",
        ),
        (&["fairness", "--seeds", "9..3"], "seed range `9..3`"),
        (&["fairness", "--missions", "0"], "at least one mission"),
        (
            &["queue", "--set", "gatherer.queue=2"],
            "conflicts with experiment queue",
        ),
        (
            &["comms", "--set", "comms.loss=0.1"],
            "conflicts with experiment comms",
        ),
        (
            &["robustness", "--set", "auction.price=first"],
            "conflicts with experiment robustness",
        ),
        (
            &["robustness", "--set", "comms.latency_to_gatherer=2"],
            "conflicts with experiment robustness",
        ),
        (&["fairness", "--full-grid"], "--full-grid is for `comms`"),
        (&["comms", "--variants", "loss-0.1"], "--variants is for"),
        (
            &["robustness", "--variants", "as-given,nope"],
            "no variant `nope`",
        ),
    ] {
        let o = experiment(args, &out);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
    for (args, says) in [
        (
            &["experiment", "merge", "--missions", "3", "x"][..],
            "merge takes",
        ),
        (
            &["experiment", "merge"],
            "needs the shards' output directories",
        ),
        (
            &["experiment", "merge", "/nonexistent-hgmp-dir"],
            "not a directory",
        ),
    ] {
        let o = hgmp(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(!out.exists(), "nothing is written on bad input");
}

/// `--transport ipc` runs each mission as real processes: the same files as in-process, and
/// nothing left in the runtime directory.
#[test]
fn a_multi_process_sample_gives_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let rt = tmp.path().join("rt");
    for (name, n) in [("fairness", "5"), ("single-type", "2")] {
        let (inproc, ipc) = (tmp.path().join("in"), tmp.path().join("ipc"));
        ok(&experiment(&[name, "--missions", n], &inproc));
        let mut args = vec!["experiment", name, "--missions", n, "--transport", "ipc"];
        args.extend(SHORT);
        args.extend(["-q", "--out", ipc.to_str().unwrap()]);
        let out = Command::new(env!("CARGO_BIN_EXE_hgmp"))
            .args(&args)
            .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
            .env("HGMP_RUNTIME_DIR", &rt)
            .output()
            .unwrap();
        ok(&out);
        let mut files: Vec<_> = std::fs::read_dir(&inproc)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        files.sort();
        assert!(files.len() >= 3, "{files:?}");
        for f in files {
            let f = f.to_str().unwrap();
            assert!(
                std::fs::read(inproc.join(f)).unwrap() == std::fs::read(ipc.join(f)).unwrap(),
                "{name}: {f} differs between the transports"
            );
        }
        let left: Vec<_> = std::fs::read_dir(&rt)
            .map(|rd| rd.map(|e| e.unwrap().path()).collect())
            .unwrap_or_default();
        assert!(left.is_empty(), "left in the runtime dir: {left:?}");
    }
    let bad = hgmp(&["experiment", "merge", "x", "--transport", "ipc"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--transport"));
}

fn files_of(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files_of(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// Every file of `a` is in `b` with the same bytes, and `b` has no other.
fn same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files_of(a), files_of(b));
    let rel = |d: &Path, f: &[PathBuf]| -> Vec<PathBuf> {
        f.iter()
            .map(|p| p.strip_prefix(d).unwrap().to_owned())
            .collect()
    };
    assert_eq!(
        rel(a, &fa),
        rel(b, &fb),
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for f in &fa {
        let other = b.join(f.strip_prefix(a).unwrap());
        assert!(
            std::fs::read(f).unwrap() == std::fs::read(&other).unwrap(),
            "{} differs from {}",
            f.display(),
            other.display()
        );
    }
}

fn merge(parts: &[PathBuf], out: &Path) {
    let mut args = vec!["experiment".to_owned(), "merge".to_owned()];
    args.extend(parts.iter().map(|p| p.display().to_string()));
    args.extend(["--out".to_owned(), out.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&hgmp(&args));
}

/// E6 on its 28 cells: the files of one run, with its three figures, and the merge of two
/// shards gives the same bytes.
#[test]
fn comms_shards_merge_into_the_files_of_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |name: &str| -> PathBuf { tmp.path().join(name) };
    ok(&experiment(
        &["comms", "--cells", "2", "--jobs", "2"],
        &d("one"),
    ));
    for i in ["1/2", "2/2"] {
        let dir = d(&format!("shard{}", &i[..1]));
        ok(&experiment(&["comms", "--cells", "2", "--shard", i], &dir));
    }
    merge(&[d("shard2"), d("shard1")], &d("merged"));
    same_files(&d("one"), &d("merged"));
    let csv = read(&d("one"), "comms.csv");
    assert_eq!(csv.lines().count(), 1 + 28 * 2, "28 cells of 2 missions");
    let header = csv.lines().next().unwrap();
    for col in [
        "comms.latency_to_hunter",
        "comms.loss",
        "comms.range",
        "comms_timeouts",
    ] {
        assert!(header.contains(col), "no column {col}: {header}");
    }
    let json: serde_json::Value = serde_json::from_str(&read(&d("one"), "comms.json")).unwrap();
    let s = &json["statistics"];
    assert_eq!(s["cells"].as_array().unwrap().len(), 28);
    assert_eq!(json["settings"]["grid"], "cross");
    for half in ["half_latency", "half_loss"] {
        let h = &s[half];
        assert!(
            h.get("at").is_some() || h.get("unavailable").is_some(),
            "{half}: {h}"
        );
    }
    for f in ["comms-latency.png", "comms-heatmap.svg", "comms-range.png"] {
        assert!(d("one").join(f).is_file(), "{f} not drawn");
    }
}

/// The robustness matrix of two variants: a run and the merge of its two shards write the same
/// files; every claim of report.md has a row with both variants.
#[test]
fn robustness_shards_merge_into_the_files_of_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |name: &str| -> PathBuf { tmp.path().join(name) };
    let args = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec![
            "robustness",
            "--variants",
            "as-given,gatherer.ordering=greedy",
            "--missions",
            "2",
            "--cells",
            "2",
            "--set",
            "mission.iterations=20",
        ];
        a.extend(extra);
        a
    };
    ok(&experiment(&args(&[]), &d("one")));
    ok(&experiment(&args(&["--shard", "1/2"]), &d("shard1")));
    ok(&experiment(&args(&["--shard", "2/2"]), &d("shard2")));
    assert!(
        !d("shard1").join("robustness.md").exists(),
        "a shard writes no matrix"
    );
    merge(&[d("shard1"), d("shard2")], &d("merged"));
    same_files(&d("one"), &d("merged"));
    let md = read(&d("one"), "robustness.md");
    assert!(md.contains("| V1 | `gatherer.ordering=greedy` |"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&read(&d("one"), "robustness.json")).unwrap();
    let claims = json["claims"].as_array().unwrap();
    assert_eq!(claims.len(), 14, "report.md's 14 claims");
    for c in claims {
        let r = c["results"].as_array().unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!(r[1]["variant"], "gatherer.ordering=greedy");
        assert_ne!(r[0]["reproduced"], "-", "{c}");
    }
    let csv = read(&d("one"), "robustness.csv");
    assert_eq!(csv.lines().count(), 1 + 14 * 2);
    assert!(d("one").join("robustness/as-given/queue.csv").is_file());
    // A shard given twice is refused.
    let again = hgmp(&[
        "experiment",
        "merge",
        d("shard1").to_str().unwrap(),
        d("shard1").to_str().unwrap(),
        "--out",
        d("bad").to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
}

/// `baselines` tiny from the command line: one map, two networks, the faults `kill-100`, three
/// seeds. The files, the figure, and paired numbers that agree with the cells they pair.
#[test]
fn baselines_writes_its_tables_figure_and_paired_tests() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    let args = [
        "baselines",
        "--maps",
        "paper",
        "--networks",
        "perfect,loss-0.2",
        "--faults",
        "kill-100",
        "--seeds",
        "0..3",
    ];
    // Kills every 100 ticks cannot fire in a mission of 100: refused, and said how to go on.
    let short = experiment(&args, &out);
    assert_eq!(short.status.code(), Some(2));
    let e = String::from_utf8_lossy(&short.stderr);
    assert!(e.contains("`--faults none` leaves"), "{e}");
    let mut long = vec!["experiment"];
    long.extend(args);
    long.extend(SHORT);
    long.extend(["--set", "mission.iterations=250", "-q", "--out"]);
    long.push(out.to_str().unwrap());
    ok(&hgmp(&long));
    let csv = read(&out, "baselines.csv");
    assert_eq!(csv.lines().count(), 1 + 5 * 2 * 3, "{csv}");
    let header = csv.lines().next().unwrap();
    assert!(header.contains("detect_to_gather_mean"), "{header}");
    assert!(header.contains(",faults,restart,"), "{header}");
    let faulted = ",kill random every=100,on-failure,";
    assert!(csv.lines().skip(1).all(|l| l.contains(faulted)), "{csv}");
    assert!(!out.join("baselines-obstacles.png").exists());
    let png = std::fs::read(out.join("baselines-paper.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(read(&out, "baselines-paper.svg").contains("network: loss-0.2"));
    let md = read(&out, "baselines.md");
    assert!(md.contains("| loss-0.2 | central |"), "{md}");
    assert!(
        md.contains("faults `kill-100`") && !md.contains("faults `none`"),
        "{md}"
    );
    let j: serde_json::Value = serde_json::from_str(&read(&out, "baselines.json")).unwrap();
    let s = &j["statistics"];
    let cells = s["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 10);
    let cell = |allocator: &str, network: &str| {
        cells
            .iter()
            .find(|c| c["allocator"] == allocator && c["network"] == network)
            .unwrap()
    };
    // Messages are counted on every network; the central planner sends none.
    let hg = cell("hunter-gatherer", "loss-0.2");
    assert!(
        hg["messages_per_gathered"]["mean"].as_f64().unwrap() > 0.0,
        "{hg}"
    );
    let central = cell("central", "loss-0.2");
    assert_eq!(central["messages_per_gathered"]["mean"], 0.0);
    let perfect = cell("hunter-gatherer", "perfect");
    assert!(
        perfect["messages_per_gathered"]["mean"].as_f64().unwrap() > 0.0,
        "{perfect}"
    );
    assert!(
        perfect["detect_to_gather"]["mean"].as_f64().unwrap() > 0.0,
        "{perfect}"
    );
    let paired = s["paired"].as_array().unwrap();
    assert_eq!(paired.len(), 4 * 2 * 5);
    for p in paired {
        let (a, net, metric) = (
            p["allocator"].as_str().unwrap(),
            p["network"].as_str().unwrap(),
            p["metric"].as_str().unwrap(),
        );
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        if metric == "eta_t" {
            assert_eq!(p["n"], 3);
            let close = |x: f64, y: f64| (x - y).abs() < 1e-9;
            assert!(close(
                f(&p["mean_reference"]),
                f(&cell("hunter-gatherer", net)["eta_t"]["mean"])
            ));
            assert!(close(
                f(&p["mean_allocator"]),
                f(&cell(a, net)["eta_t"]["mean"])
            ));
            let d = f(&p["mean_allocator"]) - f(&p["mean_reference"]);
            assert!(close(f(&p["mean_difference"]), d), "{p}");
        }
        if let Some(ci) = p["difference_ci"].get("low") {
            let (lo, hi) = (f(ci), f(&p["difference_ci"]["high"]));
            let d = f(&p["mean_difference"]);
            assert!(lo <= d && d <= hi, "{p}");
        }
        if let Some(pv) = p["t_test"].get("p") {
            let pv = f(pv);
            assert!((0.0..=1.0).contains(&pv), "{p}");
            let significant = p["verdict"] != "no significant difference";
            assert_eq!(significant, pv < 0.05, "{p}");
        }
    }
    // The levels are checked, and are for `baselines` only.
    let bad = experiment(
        &["baselines", "--networks", "latency-9"],
        &tmp.path().join("x"),
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("latency-2"));
    let bad = experiment(&["queue", "--maps", "paper"], &tmp.path().join("y"));
    assert_eq!(bad.status.code(), Some(2));
}
