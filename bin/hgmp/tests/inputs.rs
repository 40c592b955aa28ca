//! A mission never lies about itself (issue 11): input the command line cannot use is refused
//! with exit code 2 and a message naming what is wrong, before anything runs: files that never
//! end or block (devices, FIFOs, directories, huge files), missions too big for the memory
//! budget, faults that cannot fire, outputs that collide or cannot be written, mission names and
//! seeds out of range; and `replay --verify` finds an edited frame whose digest is right.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `hgmp ARGS`, killed (and the test failed) if it takes longer than `limit`: bad input must
/// be refused at once, never read forever.
fn hgmp_within(args: &[&str], limit: Duration) -> Output {
    hgmp_capped(args, limit, None)
}

/// [`hgmp_within`], with the address space capped at `cap_kib` KiB (`ulimit -v`) if given.
fn hgmp_capped(args: &[&str], limit: Duration, cap_kib: Option<u64>) -> Output {
    let rt = tempfile::tempdir().expect("a runtime dir");
    let bin = env!("CARGO_BIN_EXE_hgmp");
    let mut command = match cap_kib {
        None => Command::new(bin),
        Some(kib) => {
            let mut sh = Command::new("sh");
            sh.args([
                "-c",
                "ulimit -v \"$0\" && exec \"$@\"",
                &kib.to_string(),
                bin,
            ]);
            sh
        }
    };
    let mut child = command
        .args(args)
        .current_dir(repo())
        .env("HGMP_RUNTIME_DIR", rt.path())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the hgmp binary runs");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("hgmp {args:?} still runs after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn hgmp(args: &[&str]) -> Output {
    hgmp_within(args, Duration::from_secs(60))
}

/// The error of a refused command: exit code 2, one `error:` line that contains every needle.
fn refused(args: &[&str], needles: &[&str]) -> String {
    refused_capped(args, needles, None)
}

/// [`refused`], the address space capped at `cap_kib` KiB if given.
fn refused_capped(args: &[&str], needles: &[&str], cap_kib: Option<u64>) -> String {
    let out = hgmp_capped(args, Duration::from_secs(60), cap_kib);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "hgmp {args:?}: {err}");
    assert_eq!(err.matches("error:").count(), 1, "hgmp {args:?}: {err}");
    for n in needles {
        assert!(
            err.contains(n),
            "hgmp {args:?}: {err}\ndoes not contain: {n}"
        );
    }
    err
}

fn ok(args: &[&str]) -> String {
    let out = hgmp(args);
    assert!(
        out.status.success(),
        "hgmp {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

#[test]
fn files_that_never_end_block_or_are_too_big_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let big = dir.path().join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len((1 << 20) + 1)
        .unwrap();
    let big_hgr = dir.path().join("big.hgr");
    std::fs::File::create(&big_hgr)
        .unwrap()
        .set_len((4 << 30) + 1)
        .unwrap();
    let config = "a config file must be a regular file of at most 1 MiB (1048576 bytes)";
    let recording = "a recording must be a regular file of at most 4 GiB (4294967296 bytes)";
    let cases: Vec<(String, &str)> = vec![
        ("/dev/zero".into(), "it is a character device"),
        ("/dev/urandom".into(), "it is a character device"),
        (s(&fifo).into(), "it is a FIFO"),
        (s(dir.path()).into(), "it is a directory"),
    ];
    for (path, what) in &cases {
        let named = format!("cannot read {path}: {what}; ");
        refused(&["validate", path], &[&named, config]);
        refused(&["run", "--config", path], &[&named, config]);
        refused(&["scenario", path], &[&named, config]);
        refused(
            &["replay", path],
            &[&format!("reading {path}: {what}; "), recording],
        );
    }
    refused(
        &["validate", s(&big)],
        &[
            &format!("cannot read {}: it has 1048577 bytes; ", s(&big)),
            config,
        ],
    );
    refused(
        &["replay", "--verify", s(&big_hgr)],
        &[
            &format!("reading {}: it has 4294967297 bytes; ", s(&big_hgr)),
            recording,
        ],
    );
}

const HUGE: &[&str] = &[
    "--set",
    "grid.width=4096",
    "--set",
    "grid.height=4096",
    "--set",
    "agents.hunters=1024",
    "--set",
    "agents.gatherers=1024",
    "--set",
    "tasks.count=100000",
    // Obstacles: every gatherer caches distance fields. (Without, the explorers of one process
    // share one known map and the mission would fit in one process.)
    "--set",
    "grid.obstacles=0.1",
];

/// The address space of a refusal of `HUGE` (estimated at more than 8 GiB): 1 GiB.
const REFUSAL_CAP_KIB: u64 = 1 << 20;

#[test]
fn missions_beyond_the_memory_budget_are_refused_before_they_start() {
    let with = |first: &[&str], rest: &[&str]| -> Vec<String> {
        first
            .iter()
            .chain(HUGE)
            .chain(rest)
            .map(|a| a.to_string())
            .collect()
    };
    // Refused from the parameters alone: with its address space capped far below the
    // mission's size, nothing of that size can have been built first.
    for args in [
        with(&["run", "--transport", "inproc"], &[]),
        with(&["run"], &[]),
        with(&["validate", "config/paper.toml"], &[]),
        with(
            &["validate", "config/paper.toml"],
            &["--transport", "inproc"],
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused_capped(
            &args,
            &[
                "the mission needs about ",
                "1024 hunter",
                "more than the budget of ",
                "(the default: the smaller of 8 GiB and 3/4 of this machine's ",
                "raise the budget with --max-memory (e.g. --max-memory ",
            ],
            Some(REFUSAL_CAP_KIB),
        );
    }

    let e = refused(
        &["run", "--transport", "inproc", "--max-memory", "1M"],
        &["more than the budget of 1 MiB (--max-memory)"],
    );
    assert!(e.contains("in one process: the grid "), "{e}");
    refused(
        &["validate", "config/paper.toml", "--max-memory", "2M"],
        &["as processes: the world process ", "4 hunter processes of "],
    );
    refused(
        &[
            "experiment",
            "queue",
            "--missions",
            "1",
            "--jobs",
            "1",
            "--max-memory",
            "1M",
            "-q",
        ],
        &[
            "queue cell 0 ",
            "a mission needs about ",
            "for the 1 run at once (--jobs)",
            "more than the budget of 1 MiB: lower --jobs",
        ],
    );
    refused(
        &[
            "scenario",
            "config/scenarios/kill-gatherer.toml",
            "--max-memory",
            "1M",
        ],
        &["config/scenarios/kill-gatherer.toml: the mission needs about "],
    );
    refused(&["run", "--max-memory", "lots"], &["512M"]);
    let out = ok(&["validate", "config/paper.toml", "--max-memory", "512M"]);
    assert!(out.contains("of memory as processes"), "{out}");
}

/// Peak resident memory (VmHWM, KiB) of `hgmp ARGS`, read from /proc while it runs.
fn peak_kib(args: &[&str]) -> u64 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hgmp"))
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::null())
        .spawn()
        .expect("the hgmp binary runs");
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    while child.try_wait().expect("wait").is_none() {
        let hwm = std::fs::read_to_string(&status).ok().and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("VmHWM:"))?.to_owned();
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        });
        peak = peak.max(hwm.unwrap_or(0));
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(child.wait().unwrap().success(), "hgmp {args:?} failed");
    peak
}

/// The estimate against reality: for mid-size in-process missions, one open and one with
/// obstacles (whose gatherers cache distance fields), the estimate is above the measured peak
/// resident memory and below twice it. (Measured when the explorers began to share one known
/// map in one process: 16.7 MiB against 19.0 MiB estimated, and 31.3 MiB against 50.1 MiB; see
/// `hgmp_model::memory` for more.)
#[test]
fn the_memory_estimate_is_within_twice_the_peak() {
    let cases: [&[&str]; 2] = [
        &[
            "grid.width=512",
            "grid.height=512",
            "agents.hunters=16",
            "agents.gatherers=8",
            "tasks.count=200",
            "mission.iterations=200",
        ],
        &[
            "grid.width=192",
            "grid.height=192",
            "grid.obstacles=0.1",
            "agents.hunters=32",
            "agents.gatherers=4",
            "tasks.count=300",
            "mission.iterations=100",
        ],
    ];
    for sets in cases {
        let overrides: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let params = hgmp_config::parse("", Path::new("."), &overrides).expect("a valid mission");
        let estimate = params.memory_estimate().in_process();
        let mut args = vec!["run", "--transport", "inproc", "-q"];
        for o in sets {
            args.extend(["--set", o]);
        }
        let measured = peak_kib(&args) * 1024;
        let mib = |b: u64| b as f64 / (1 << 20) as f64;
        eprintln!(
            "{sets:?}: peak {:.1} MiB, estimate {:.1} MiB",
            mib(measured),
            mib(estimate)
        );
        assert!(
            measured <= estimate && estimate <= 2 * measured,
            "{sets:?}: peak {:.1} MiB, estimate {:.1} MiB",
            mib(measured),
            mib(estimate)
        );
    }
}

#[test]
fn faults_that_cannot_fire_are_refused() {
    for (fault, says) in [
        (
            "kill gatherer:7 at=10",
            "--fault \"kill gatherer:7 at=10\": target \"gatherer:7\" names an agent the \
             mission does not have: `agents.gatherers` = 2 (allowed: gatherer:0 to gatherer:1)",
        ),
        (
            "kill gatherer:1 at=5000",
            "--fault \"kill gatherer:1 at=5000\": `at` = 5000 is after the mission: `at` must \
             be at most the mission's last tick, 999 (`mission.iterations` = 1000)",
        ),
        (
            "kill random every=10 from=1200",
            "`from` = 1200 is after the mission",
        ),
        (
            "crash hunter rate=0.1 until=1000",
            "`until` = 1000 is after the mission",
        ),
        (
            "kill random every=10 from=50 until=20",
            "`until` = 20 is before `from` = 50: no tick is left",
        ),
        ("kill generalist at=3", "the mission has no generalists"),
    ] {
        refused(&["run", "--fault", fault], &[says]);
    }
    // With the team and iterations as the overrides leave them.
    refused(
        &[
            "run",
            "--set",
            "mission.iterations=100",
            "--fault",
            "kill gatherer:1 at=100",
        ],
        &[
            "`at` = 100 is after the mission",
            "(`mission.iterations` = 100)",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("f.toml");
    std::fs::write(
        &cfg,
        "[[faults]]\nkind = \"kill\"\ntarget = \"gatherer:1\"\nat = 10\n\
         [[restart.agents]]\ntarget = \"hunter:3\"\npolicy = \"never\"\n",
    )
    .unwrap();
    ok(&["validate", s(&cfg)]);
    let fault = format!(
        "{}: faults[0] (kill gatherer:1 at=10): target \"gatherer:1\" names an agent the \
         mission does not have: `agents.gatherers` = 1",
        s(&cfg)
    );
    refused(
        &["validate", s(&cfg), "--set", "agents.gatherers=1"],
        &[&fault],
    );
    refused(
        &["run", "--config", s(&cfg), "--set", "agents.gatherers=1"],
        &[&fault],
    );
    refused(
        &["validate", s(&cfg), "--set", "agents.hunters=2"],
        &["restart.agents[0]: target \"hunter:3\" names an agent the mission does not have"],
    );
    refused(
        &["validate", s(&cfg), "--set", "mission.iterations=10"],
        &["faults[0] (kill gatherer:1 at=10): `at` = 10 is after the mission"],
    );
}

#[test]
fn outputs_are_checked_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let x = dir.path().join("x.hgr");
    let same = dir.path().join(".").join("x.hgr");
    refused(
        &["run", "--record", s(&x), "--json", s(&same)],
        &[&format!(
            "--record {}: is the same file as --json {}: give each output its own file",
            s(&x),
            s(&same)
        )],
    );
    assert!(!x.exists(), "nothing was written");
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, "").unwrap();
    refused(
        &["run", "--config", s(&cfg), "--csv", s(&cfg)],
        &[&format!(
            "is the config file {}: it would be overwritten",
            s(&cfg)
        )],
    );
    assert_eq!(std::fs::read(&cfg).unwrap(), b"");
    let missing = dir.path().join("no/r.json");
    for flag in ["--json", "--csv", "--digests", "--record"] {
        refused(
            &["run", "--transport", "inproc", flag, s(&missing)],
            &[&format!(
                "{flag} {}: the folder {} does not exist",
                s(&missing),
                s(&dir.path().join("no"))
            )],
        );
        refused(
            &["run", flag, s(dir.path())],
            &[&format!("{flag} {}: is a folder", s(dir.path()))],
        );
    }
    refused(
        &["run", "--log-dir", "/dev/full"],
        &["--log-dir /dev/full: is a character device, not a folder"],
    );
    refused(
        &["run", "--log-dir", s(&cfg)],
        &[&format!("--log-dir {}: is a file, not a folder", s(&cfg))],
    );
    refused(
        &["world", "--mission", "w1", "--json", s(&missing)],
        &["the folder"],
    );
    refused(
        &["world", "--mission", "w1", "--log-dir", "/dev/full"],
        &["--log-dir /dev/full: is a character device, not a folder"],
    );
    refused(
        &[
            "scenario",
            "config/scenarios/kill-gatherer.toml",
            "--junit",
            s(&missing),
        ],
        &[&format!("--junit {}: the folder", s(&missing))],
    );
}

#[test]
fn mission_names_and_seeds_out_of_range_are_refused() {
    for name in ["-x", "_x", ""] {
        refused(
            &["run", &format!("--mission={name}")],
            &[&format!(
                "--mission: mission name {name:?} is not valid: use 1 to 64 characters of A-Z \
                 a-z 0-9 _ -, the first a letter or digit"
            )],
        );
    }
    refused(
        &["run", "--seed", "9223372036854775808"],
        &["too large: seeds are non-negative integers, from 0 to 9223372036854775807"],
    );
    refused(
        &["run", "--seed", "-1"],
        &["negative: seeds are non-negative integers, from 0 to 9223372036854775807"],
    );
    refused(&["run", "--seed", "seven"], &["not an integer: seeds are"]);
    refused(
        &[
            "validate",
            "config/paper.toml",
            "--set",
            "mission.seed=9223372036854775808",
        ],
        &[
            "`mission.seed` = 9223372036854775808 is out of range (allowed: 0..=9223372036854775807)",
        ],
    );
    let out = ok(&[
        "run",
        "--transport",
        "inproc",
        "-q",
        "--seed",
        "9223372036854775807",
        "--set",
        "mission.iterations=5",
    ]);
    assert!(out.is_empty(), "{out}");
}

/// A recorded frame edited, and every record checksummed anew: `replay --verify` names the
/// first tick and field that differ from the re-simulation, though the digests agree.
#[test]
fn replay_verify_finds_an_edited_frame() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("m.hgr");
    let small = [
        "--set",
        "grid.width=30",
        "--set",
        "grid.height=20",
        "--set",
        "mission.iterations=60",
    ];
    let mut args = vec!["run", "--transport", "inproc", "-q", "--record", s(&rec)];
    args.extend(small);
    ok(&args);
    ok(&["replay", "--verify", s(&rec)]);

    // An output over the recording would destroy it: refused before anything is written.
    let before = std::fs::read(&rec).unwrap();
    refused(
        &["replay", s(&rec), "--json", s(&rec)],
        &[&format!(
            "--json {}: is the recording {}: it would be overwritten",
            s(&rec),
            s(&rec)
        )],
    );
    assert_eq!(std::fs::read(&rec).unwrap(), before);

    let r = hgmp_record::Recording::read_file(&rec).expect("a recording");
    let mut w = hgmp_record::Writer::new(Vec::new(), &r.header).expect("a header");
    for f in &r.frames {
        let mut f = f.clone();
        if f.tick == 17 {
            f.agents[0].distance += 3.0;
        }
        w.frame(&f).expect("a frame");
    }
    let bytes = w.end(r.end.as_ref().expect("an end")).expect("the end");
    let edited = dir.path().join("edited.hgr");
    std::fs::write(&edited, bytes).unwrap();
    let out = hgmp(&["replay", "--verify", s(&edited)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let recorded = r.frames[17].agents[0].distance + 3.0;
    assert!(
        err.contains(&format!(
            "tick 17 differs from the re-simulation: agents[0].distance: recorded {recorded:?}, \
             re-simulated {:?}",
            r.frames[17].agents[0].distance
        )),
        "{err}"
    );
}
