//! Faults as users meet them: the project's scenario files (the same `hgmp scenario` users run,
//! with JUnit XML), a world killed or interrupted mid-mission (the report so far, marked
//! incomplete, and nothing left), and fixture agents that hang after joining or ignore SIGTERM.

mod support;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use support::{Mission, repo, spawn_agents, spawn_world, wait_with_watchdog, watchdog};

const T: Duration = Duration::from_secs(120);

fn scenario_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join("config/scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

fn json(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

#[test]
fn the_scenario_files_pass() {
    let files = scenario_files();
    assert!(files.iter().any(|f| f.ends_with("chaos.toml")));
    let m = Mission::new("scenarios");
    let junit = m.path("junit.xml");
    let mut c = m.hgmp();
    c.arg("scenario").args(&files).arg("--junit").arg(&junit);
    let o = watchdog(c, Duration::from_secs(600));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let passes = stdout.lines().filter(|l| l.starts_with("  PASS ")).count();
    assert!(passes >= 30, "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains(&format!("tests=\"{passes}\" failures=\"0\" errors=\"0\"")),
        "{xml}"
    );
    assert_eq!(xml.matches("<testsuite ").count(), files.len());
    m.assert_clean();
}

#[test]
fn a_failing_or_unreadable_expectation_is_reported() {
    let m = Mission::new("scenario-fail");
    let file = m.path("fail.toml");
    std::fs::write(
        &file,
        "[mission]\niterations = 30\n[[expect]]\ncheck = \"mission.gathered > 100000\"\n\
         [[expect]]\ncheck = \"tasks.lost == 0\"\n",
    )
    .unwrap();
    let junit = m.path("j.xml");
    let mut c = m.hgmp();
    c.arg("scenario").arg(&file).arg("--junit").arg(&junit);
    let o = watchdog(c, T);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAIL mission.gathered > 100000: observed mission.gathered = "),
        "{stdout}"
    );
    assert!(stdout.contains("PASS tasks.lost == 0"), "{stdout}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("failures=\"1\""), "{xml}");
    // A check that cannot be read: exit code 2 before anything runs, naming it.
    std::fs::write(&file, "[[expect]]\ncheck = \"tasks.lost is zero\"\n").unwrap();
    let mut c = m.hgmp();
    c.arg("scenario").arg(&file);
    let o = watchdog(c, T);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("unknown operator `is`"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A report path that does not exist: refused before the mission runs, with a suggestion.
    // (The largest benchmark's mission for ten million ticks, the memory budget raised to let
    // it start: had it run first, this would take more than an hour even in a release build.)
    std::fs::write(
        &file,
        "[grid]\nwidth = 1000\nheight = 1000\n[agents]\nhunters = 40\ngatherers = 20\n\
         [tasks]\ncount = 500\n[mission]\niterations = 10000000\n\
         [[expect]]\ncheck = \"mission.gamma_tt > 0\"\n",
    )
    .unwrap();
    let mut c = m.hgmp();
    c.args(["scenario", "--max-memory", "1T"]).arg(&file);
    let started = Instant::now();
    let o = watchdog(c, T);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("did you mean `mission.gamma_t`?"), "{err}");
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "it ran the mission first"
    );
    m.assert_clean();
}

/// The pid of this mission's world process, once it runs.
fn world_pid(m: &Mission) -> u32 {
    let end = Instant::now() + T;
    loop {
        let found = support::processes_naming(&m.name)
            .into_iter()
            .find(|p| p.contains(" world "));
        if let Some(p) = found {
            return p
                .trim_start_matches("pid ")
                .split(':')
                .next()
                .unwrap()
                .parse()
                .unwrap();
        }
        assert!(Instant::now() < end, "no world process for {}", m.name);
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `hgmp run` of a long mission, in its own process group, recording to `r.hgr` beside `json`.
fn long_run(m: &Mission, json: &std::path::Path) -> std::process::Child {
    use std::os::unix::process::CommandExt;
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--config",
        "config/paper.toml",
    ])
    .args(["--set", "mission.iterations=1000000", "--json"])
    .arg(json)
    .arg("--record")
    .arg(m.path("r.hgr"))
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .process_group(0);
    c.spawn().expect("hgmp run starts")
}

/// Wait until the recording holds more than 50 ticks (about 420 bytes a tick).
fn wait_for_ticks(m: &Mission) {
    let rec = m.path("r.hgr");
    let end = Instant::now() + T;
    while std::fs::metadata(&rec).map_or(0, |md| md.len()) < 2000 + 420 * 60 {
        assert!(Instant::now() < end, "the mission never ran 50 ticks");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_killed_world_leaves_the_report_so_far() {
    let m = Mission::new("world-killed");
    let report = m.path("r.json");
    let run = long_run(&m, &report);
    let pid = world_pid(&m);
    wait_for_ticks(&m);
    Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status()
        .unwrap();
    let o = wait_with_watchdog(run, T);
    assert_eq!(o.status.code(), Some(1));
    // One line, from the launcher, naming the world and how it died (not one per agent).
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: the world process was killed (signal: 9 (SIGKILL)) after ")
            && stderr.contains("marked incomplete"),
        "{stderr}"
    );
    let r = json(&report);
    assert_eq!(r["complete"], false);
    let ticks = r["mission"]["ticks"].as_u64().unwrap();
    assert!(ticks >= 50 && ticks.is_multiple_of(50), "{ticks}");
    assert_eq!(r["tasks"]["lost"], 0);
    m.assert_clean();
}

#[test]
fn ctrl_c_writes_the_report_so_far() {
    let m = Mission::new("ctrl-c");
    let report = m.path("r.json");
    let run = long_run(&m, &report);
    world_pid(&m);
    wait_for_ticks(&m);
    // As a terminal does: SIGINT to the whole process group.
    let pgid = run.id();
    Command::new("kill")
        .args(["-s", "INT", "--", &format!("-{pgid}")])
        .status()
        .unwrap();
    let o = wait_with_watchdog(run, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    // Every process got the SIGINT; one line says it, no colour codes off a terminal.
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: interrupted by a signal after ") && !stderr.contains('\x1b'),
        "{stderr}"
    );
    let r = json(&report);
    assert_eq!(r["complete"], false, "{stderr}");
    assert!(r["mission"]["ticks"].as_u64().unwrap() >= 50);
    m.assert_clean();
}

#[test]
fn fixture_agents_that_hang_or_ignore_sigterm() {
    let m = Mission::new("fixtures");
    let report = m.path("r.json");
    let world = spawn_world(
        &m,
        &[
            "--config",
            "config/paper.toml",
            "--set",
            "mission.iterations=300",
            "--set",
            "runtime.phase_deadline_ms=200",
            "--json",
            report.to_str().unwrap(),
        ],
    );
    let mut agents = spawn_agents(
        &m,
        &[("hunter", 1), ("hunter", 2), ("hunter", 3), ("gatherer", 0)],
    );
    let spawn = |role: &str, id: &str, flag: &str| {
        let mut c = m.hgmp();
        c.args([role, "--mission", &m.name, "--id", id, flag])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut hanging = spawn("gatherer", "1", "--hang-after-join");
    let stubborn = spawn("hunter", "0", "--ignore-sigterm");
    // SIGTERM the stubborn hunter while the mission runs: it goes on.
    std::thread::sleep(Duration::from_millis(1500));
    Command::new("kill")
        .args(["-TERM", &stubborn.id().to_string()])
        .status()
        .unwrap();
    let o = wait_with_watchdog(world, T);
    // It ran to its end without gatherer:1: complete, but degraded (exit code 3).
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = json(&report);
    assert_eq!(r["mission"]["ticks"], 300);
    assert_eq!(r["complete"], true);
    let why = r["degraded"][0].as_str().unwrap();
    assert!(why.starts_with("gatherer:1 lost in tick 0"), "{why}");
    let dets = r["faults"]["detections"].as_array().unwrap();
    // The hanging gatherer is given up on by the deadlines; the hunter that ignored SIGTERM is
    // still counted in and did its work.
    assert_eq!(dets.len(), 1, "{dets:?}");
    assert_eq!(dets[0]["agent"], "gatherer:1");
    assert_eq!(dets[0]["how"], "deadline");
    assert_eq!(r["tasks"]["lost"], 0);
    assert_eq!(r["tasks"]["invariant_breaks"], 0);
    agents.push(stubborn);
    for a in agents {
        let o = wait_with_watchdog(a, T);
        assert!(o.status.success());
    }
    // The hanging process never leaves by itself.
    assert!(hanging.try_wait().unwrap().is_none());
    hanging.kill().unwrap();
    hanging.wait().unwrap();
    m.assert_clean();
}
