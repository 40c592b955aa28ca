//! `hgmp experiment` as a user meets it: files written, shards merged into the bytes of one run
//! with any number of threads, and exit code 2 for bad input.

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
