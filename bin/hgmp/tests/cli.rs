//! The command line as a user meets it: runs, reports from separate processes, exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hgmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hgmp"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("the hgmp binary runs")
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn two_processes_write_the_same_report() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.json");
    let b = dir.path().join("b.json");
    for path in [&a, &b] {
        let out = hgmp(&[
            "run",
            "--transport",
            "inproc",
            "--config",
            "config/paper.toml",
            "--seed",
            "7",
            "-q",
            "--json",
            path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (ja, jb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(!ja.is_empty());
    assert_eq!(ja, jb);
}

#[test]
fn summary_csv_and_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("agents.csv");
    let json = dir.path().join("r.json");
    let out = hgmp(&[
        "run",
        "--config",
        "config/paper.toml",
        "--seed",
        "3",
        "--set",
        "gatherer.queue=10",
        "--set",
        "auction.price=first",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for word in [
        "gamma_t",
        "eta_t",
        "agreements",
        "bargains",
        "auctions",
        "rejected offers",
        "dropped",
        "authors' score",
        "hunter",
        "gatherer",
    ] {
        assert!(stdout.contains(word), "summary lacks {word}:\n{stdout}");
    }
    let csv = std::fs::read_to_string(csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 7, "header + 6 agents:\n{csv}");
    assert!(lines[0].starts_with("role,id,tasks,cost,eta"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert_eq!(v["config"]["gatherer_queue"], 10);
    assert_eq!(v["config"]["auction_price"], "first");
    assert_eq!(v["mission"]["seed"], 3);
}

#[test]
fn bad_input_exits_with_2_and_names_the_problem() {
    let out = hgmp(&[
        "run",
        "--config",
        "config/paper.toml",
        "--set",
        "gatherer.queue=0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("gatherer.queue"), "{err}");

    let out = hgmp(&["validate", "config/paper.toml", "--set", "grid.widht=3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("grid.widht"));

    let out = hgmp(&["validate", "no/such/file.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/file.toml"));

    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[grid]\nmap = \"broken.map\"\n").unwrap();
    std::fs::write(
        dir.path().join("broken.map"),
        "type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n",
    )
    .unwrap();
    let out = hgmp(&["validate", cfg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 6"), "{err}");
}

#[test]
fn validate_accepts_every_shipped_config() {
    for entry in std::fs::read_dir(repo().join("config")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = hgmp(&["validate", path.to_str().unwrap()]);
            assert!(
                out.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(String::from_utf8_lossy(&out.stdout).contains("ok"));
        }
    }
}

/// `hgmp run FILE` is `hgmp run --config FILE` (issue 15); both at once is an error (exit 2);
/// `hgmp --help` lists the exit codes.
#[test]
fn the_config_as_a_positional_argument_and_the_exit_codes_in_help() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    let cfg = repo().join("config/paper.toml");
    let common = [
        "--transport",
        "inproc",
        "-q",
        "--set",
        "mission.iterations=50",
    ];
    let o = hgmp(
        &[
            &["run", cfg.to_str().unwrap(), "--json", a.to_str().unwrap()][..],
            &common,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = hgmp(
        &[
            &[
                "run",
                "--config",
                cfg.to_str().unwrap(),
                "--json",
                b.to_str().unwrap(),
            ][..],
            &common,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // A positional config that is not there is named, exit 2.
    let o = hgmp(&[&["run", "config/nope.toml"][..], &common].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("config/nope.toml"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = hgmp(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        cfg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let help = String::from_utf8_lossy(&hgmp(&["--help"]).stdout).into_owned();
    for line in [
        "Exit codes",
        "  0  done",
        "  1  failed or interrupted",
        "  2  bad input",
        "  3  complete but degraded",
    ] {
        assert!(help.contains(line), "{line}: {help}");
    }
}

#[test]
fn a_mission_across_hosts_without_hgmp_bridge_beside_hgmp_says_how_to_get_it() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let lone = bin.join("hgmp");
    std::fs::copy(env!("CARGO_BIN_EXE_hgmp"), &lone).unwrap();
    let rt = dir.path().join("rt");
    let runs = [
        vec![
            "world",
            "--mission",
            "nobridge",
            "--config",
            "config/paper.toml",
            "--listen",
            "tcp/127.0.0.1:0",
            "--remote",
            "gatherer:1",
        ],
        vec![
            "gatherer",
            "--mission",
            "nobridge",
            "--id",
            "1",
            "--connect",
            "tcp/127.0.0.1:1",
        ],
        vec!["bridge", "--mission", "nobridge", "--local", "gatherer:1"],
        vec![
            "watch",
            "--mission",
            "nobridge",
            "--connect",
            "tcp/127.0.0.1:1",
        ],
    ];
    for args in runs {
        let o = Command::new(&lone)
            .args(&args)
            .current_dir(repo())
            .env("HGMP_RUNTIME_DIR", &rt)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let install = format!(
            "`cargo install --path bin/hgmp-bridge --locked --root {}`",
            dir.path().display()
        );
        assert!(
            err.contains("needs hgmp-bridge") && err.contains(&install),
            "{args:?}: {err}"
        );
        let left: Vec<_> = std::fs::read_dir(&rt)
            .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        assert!(left.is_empty(), "{args:?}: nothing started, yet {left:?}");
    }
}
