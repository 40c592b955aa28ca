//! However a mission's process ends, what the mission says is true: a world killed with SIGKILL
//! is named in `degraded`; an agent ended by SIGTERM failed (and `on-failure` restarts it); a
//! runtime folder that is a file is bad input; `-` is standard output for every report, never a
//! file named `-`; a recording cut short does not verify as a mission.

mod support;

use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use support::{Mission, wait_with_watchdog, watchdog};

const T: Duration = Duration::from_secs(180);

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// `hgmp run` of this mission with `args`, its report in `ipc.json` and its recording (which
/// tells how far it is) in `ipc.hgr`.
fn start_run(m: &Mission, args: &[&str]) -> Child {
    let mut c = m.hgmp();
    c.args(["run", "-q", "--mission", &m.name])
        .args(args)
        .arg("--record")
        .arg(m.path("ipc.hgr"))
        .arg("--json")
        .arg(m.path("ipc.json"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    c.spawn().expect("hgmp run starts")
}

fn wait_for_ticks(m: &Mission, ticks: u64) {
    let end = Instant::now() + T;
    while std::fs::metadata(m.path("ipc.hgr")).map_or(0, |md| md.len()) < 2000 + 420 * ticks {
        assert!(Instant::now() < end, "the mission never ran {ticks} ticks");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The pid of this mission's live process whose command line has all of `words`.
fn find(m: &Mission, words: &[&str]) -> u32 {
    let end = Instant::now() + T;
    loop {
        let pid = support::processes_naming(&m.name)
            .into_iter()
            .find(|p| words.iter().all(|w| p.contains(w)))
            .and_then(|p| p.trim_start_matches("pid ").split(':').next()?.parse().ok());
        if let Some(pid) = pid {
            return pid;
        }
        assert!(Instant::now() < end, "no process {words:?}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn kill(pid: u32, sig: &str) {
    Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap();
}

#[test]
fn a_world_killed_with_sigkill_is_named_in_degraded() {
    let m = Mission::new("end-world-killed");
    let run = start_run(&m, &["--set", "mission.iterations=1000000"]);
    // Past the world's first partial reports (every 50 ticks), which the launcher keeps.
    wait_for_ticks(&m, 150);
    kill(find(&m, &[" world "]), "-KILL");
    let o = wait_with_watchdog(run, T);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = json(&m.path("ipc.json"));
    assert_eq!(r["complete"], false);
    let ticks = r["mission"]["ticks"].as_u64().unwrap();
    assert_eq!(
        r["degraded"][0],
        format!("stopped after {ticks} ticks: the world process died, signal 9 (SIGKILL)")
    );
    m.assert_clean();
}

#[test]
fn an_agent_ended_by_sigterm_failed_and_on_failure_restarts_it() {
    let m = Mission::new("end-agent-term");
    let run = start_run(
        &m,
        &[
            "--restart",
            "on-failure",
            "--set",
            "mission.iterations=1500",
        ],
    );
    wait_for_ticks(&m, 30);
    kill(find(&m, &["hunter", "--id 2"]), "-TERM");
    let o = wait_with_watchdog(run, T);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let r = json(&m.path("ipc.json"));
    let back: Vec<&serde_json::Value> = r["faults"]["recoveries"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["agent"] == "hunter:2")
        .collect();
    assert_eq!(back.len(), 1, "{}", r["faults"]);
    assert_eq!(back[0]["how"], "restart");
    m.assert_clean();
}

#[test]
fn a_runtime_folder_that_is_a_file_is_bad_input() {
    let m = Mission::new("end-rt-file");
    let file = m.path("not-a-folder");
    std::fs::write(&file, "").unwrap();
    for args in [
        &["run", "-q", "--set", "mission.iterations=10"][..],
        &["world", "--mission", &m.name],
    ] {
        let mut c = m.hgmp();
        c.env("HGMP_RUNTIME_DIR", &file).args(args);
        let o = watchdog(c, T);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("is a file, not a folder"),
            "{}",
            stderr(&o)
        );
    }
    m.assert_clean();
}

#[test]
fn a_dash_is_standard_output_for_every_report() {
    let m = Mission::new("end-dash");
    let short = ["--set", "mission.iterations=40"];
    // Run where a file named `-` would land, to see that none does.
    let hgmp = |args: &[&str]| {
        let mut c = m.hgmp();
        c.current_dir(m.dir.path()).args(args).args(short);
        watchdog(c, T)
    };
    let want = m.path("want.json");
    let o = hgmp(&[
        "run",
        "-q",
        "--transport",
        "inproc",
        "--json",
        want.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = std::fs::read_to_string(want).unwrap();
    for (transport, flag) in [
        ("inproc", "--json"),
        ("ipc", "--json"),
        ("inproc", "--csv"),
        ("inproc", "--digests"),
    ] {
        let o = hgmp(&[
            "run",
            "--mission",
            &m.name,
            "--transport",
            transport,
            flag,
            "-",
        ]);
        assert!(o.status.success(), "{transport} {flag}: {}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        match flag {
            "--json" => assert_eq!(out, want, "{transport}"),
            "--csv" => assert!(out.starts_with("role,"), "{out}"),
            _ => assert!(out.lines().count() == 40, "{out}"),
        }
        // The summary is not in the report's way.
        assert!(stderr(&o).contains("gathered"), "{}", stderr(&o));
        assert!(
            !m.dir.path().join("-").exists(),
            "{transport} {flag} wrote a file named -"
        );
    }
    let o = hgmp(&[
        "run",
        "--transport",
        "inproc",
        "--json",
        "-",
        "--timings",
        "-",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("standard output already"),
        "{}",
        stderr(&o)
    );
    let o = hgmp(&["run", "--transport", "inproc", "--record", "-"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // And the recorded report of `replay --json -`.
    let rec = m.path("r.hgr");
    let o = hgmp(&[
        "run",
        "-q",
        "--transport",
        "inproc",
        "--record",
        rec.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut c = m.hgmp();
    c.current_dir(m.dir.path())
        .args(["replay", "--json", "-"])
        .arg(&rec);
    let o = watchdog(c, T);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout), want);
    assert!(!m.dir.path().join("-").exists());
    m.assert_clean();
}

#[test]
fn verifying_a_truncated_recording_fails_and_says_how_far_it_matched() {
    let m = Mission::new("end-truncated");
    let rec = m.path("r.hgr");
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--transport",
        "inproc",
        "--set",
        "mission.iterations=60",
    ])
    .arg("--record")
    .arg(&rec);
    assert!(watchdog(c, T).status.success());
    let bytes = std::fs::read(&rec).unwrap();
    std::fs::write(&rec, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let frames = hgmp_record::Recording::read_file(&rec)
        .expect("a truncated recording reads")
        .frames
        .len();
    assert!(frames > 0 && frames < 60, "{frames} frames");
    let mut c = m.hgmp();
    c.args(["replay", "--verify"]).arg(&rec);
    let o = watchdog(c, T);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "the recording is cut short: {frames} of 60 ticks verified"
        )),
        "{}",
        stderr(&o)
    );
}
