//! `hgmp experiment faults` (E7) from the command line, on a small grid: its files, a summary
//! whose cells account for every mission with no task lost, its shards joined by `merge` into
//! the files of one run, and its refused flags.

use std::process::{Command, Output};

fn hgmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hgmp"))
        .args(args)
        .output()
        .expect("run hgmp")
}

#[test]
fn e7_writes_its_files_and_loses_no_task() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let o = hgmp(&[
        "experiment",
        "faults",
        "--cells",
        "3",
        "--jobs",
        "2",
        "--quiet",
        "--set",
        "mission.iterations=200",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["faults.csv", "faults.json", "faults.png", "faults.svg"] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("faults.json")).unwrap()).unwrap();
    let s = &s["statistics"];
    let cells = s["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 37);
    assert!(cells.iter().all(|c| c["missions"] == 3));
    assert_eq!(s["tasks_lost"], 0);
    assert_eq!(s["tasks_duplicated"], 0);
    assert_eq!(s["invariant_breaks"], 0);
    assert_eq!(s["paired"].as_array().unwrap().len(), 36 * 2);
    // Killing at the highest rate with no restart plays kills.
    let hard = cells
        .iter()
        .find(|c| c["role"] == "gatherer" && c["rate"] == 0.01 && c["policy"] == "never")
        .unwrap();
    assert!(hard["kills"].as_f64().unwrap() > 0.0, "{hard}");
    let csv = std::fs::read_to_string(dir.path().join("faults.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 37 * 3);
}

#[test]
fn e7_shards_merge_into_the_files_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, shard: Option<&str>| {
        let out = dir.path().join(name);
        let mut args = vec!["experiment", "faults", "--cells", "2", "--quiet"];
        args.extend(["--set", "mission.iterations=100", "--out"]);
        args.push(out.to_str().unwrap());
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let o = hgmp(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let whole = run("whole", None);
    let parts = [run("one", Some("1/2")), run("two", Some("2/2"))];
    assert!(
        !parts[0].join("faults.png").exists(),
        "a shard draws no figure"
    );
    let merged = dir.path().join("merged");
    let o = hgmp(&[
        "experiment",
        "merge",
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
        "--quiet",
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["faults.csv", "faults.json", "faults.png", "faults.svg"] {
        let (a, b) = (whole.join(f), merged.join(f));
        assert!(
            std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn e7_refuses_what_it_sets_and_flags_of_others() {
    let o = hgmp(&["experiment", "faults", "--set", "mission.recovery_window=3"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("mission.recovery_window"));
    let o = hgmp(&["experiment", "faults", "--full-grid"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--full-grid"));
}
