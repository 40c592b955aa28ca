//! `hgmp run --external AGENTS`: the launcher starts the world and every agent but those, which
//! are started by hand and join as any agent does. The mission is the in-process one, byte for
//! byte; an external agent that never comes is named; one killed and started again rejoins.

mod support;

use std::process::Stdio;
use std::time::Duration;
use support::{Mission, spawn_agents, wait_with_watchdog, watchdog};

/// `hgmp run --external` with `args`, and the external agents started by hand meanwhile: the
/// run's JSON and digests (the agents' exit status checked).
fn run_external(m: &Mission, external: &[(&str, u32)], args: &[&str]) -> (String, String) {
    let (json, dig) = (m.path("ext.json"), m.path("ext.digests"));
    let names: Vec<String> = external.iter().map(|(r, i)| format!("{r}:{i}")).collect();
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--external",
        &names.join(","),
    ])
    .args(args)
    .arg("--json")
    .arg(&json)
    .arg("--digests")
    .arg(&dig);
    let run = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hgmp run starts");
    // Started at once: an agent waits for the world to create the mission.
    let agents = spawn_agents(m, external);
    let o = wait_with_watchdog(run, Duration::from_secs(120));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for a in agents {
        let o = wait_with_watchdog(a, Duration::from_secs(30));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    (
        std::fs::read_to_string(json).unwrap(),
        std::fs::read_to_string(dig).unwrap(),
    )
}

fn inproc(m: &Mission, args: &[&str]) -> (String, String) {
    let (json, dig) = (m.path("in.json"), m.path("in.digests"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc"])
        .args(args)
        .arg("--json")
        .arg(&json)
        .arg("--digests")
        .arg(&dig);
    let o = watchdog(c, Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (
        std::fs::read_to_string(json).unwrap(),
        std::fs::read_to_string(dig).unwrap(),
    )
}

#[test]
fn agents_started_by_hand_give_the_in_process_mission() {
    let m = Mission::new("external-same");
    for (external, args) in [
        (
            &[("gatherer", 1)][..],
            &["--seed", "2", "--set", "allocator=greedy"][..],
        ),
        (
            &[("hunter", 0), ("gatherer", 0)][..],
            &["--config", "config/obstacles.toml", "--seed", "1"][..],
        ),
    ] {
        let (jext, dext) = run_external(&m, external, args);
        let (jin, din) = inproc(&m, args);
        assert!(dext == din, "{external:?} {args:?}: digests differ");
        assert!(jext == jin, "{external:?} {args:?}: reports differ");
        m.assert_clean();
    }
}

#[test]
fn an_external_agent_that_never_comes_is_named() {
    let m = Mission::new("external-missing");
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--external",
        "gatherer:1",
    ])
    .args(["--set", "runtime.join_timeout_ms=1500"]);
    let o = watchdog(c, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no agent joined for 1500 ms (runtime.join_timeout_ms); missing: gatherer:1"),
        "{err}"
    );
    m.assert_clean();
}

#[test]
fn an_external_agent_killed_and_started_again_rejoins() {
    let m = Mission::new("external-rejoin");
    let json = m.path("rejoin.json");
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--external",
        "gatherer:1",
    ])
    .args(["--set", "allocator=greedy", "--pace-ms", "4", "--json"])
    .arg(&json);
    let run = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hgmp run starts");
    let logs = m.path("logs");
    let mut first = m
        .hgmp()
        .args(["gatherer", "--mission", &m.name, "--id", "1", "--log-dir"])
        .arg(&logs)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("an agent starts");
    // Killed once it joined, about a quarter into the 1000 ticks of at least 4 ms.
    let log = logs.join("gatherer-1.log");
    let end = std::time::Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(&log).is_ok_and(|t| t.contains("joined mission")) {
        assert!(std::time::Instant::now() < end, "gatherer:1 never joined");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    first.kill().expect("a kill");
    let _ = first.wait();
    std::thread::sleep(Duration::from_millis(300));
    let again = spawn_agents(&m, &[("gatherer", 1)]).remove(0);
    let o = wait_with_watchdog(run, Duration::from_secs(120));
    let err = String::from_utf8_lossy(&o.stderr);
    // Complete but degraded: the loss and the rejoin are in the report.
    assert_eq!(o.status.code(), Some(3), "{err}");
    let o = wait_with_watchdog(again, Duration::from_secs(30));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert_eq!(report["complete"], true);
    assert_eq!(report["mission"]["agents_lost"], 1);
    assert_eq!(report["mission"]["agents_rejoined"], 1);
    m.assert_clean();
}

#[test]
fn bad_external_agents_are_bad_input() {
    let m = Mission::new("external-bad");
    for (args, says) in [
        (
            &["--external", "gatherer:1"][..],
            "--external needs --mission NAME",
        ),
        (
            &["--mission", &m.name, "--external", "gatherer:9"][..],
            "--external gatherer:9: the mission has no such agent",
        ),
        (
            &[
                "--mission",
                &m.name,
                "--external",
                "gatherer:1",
                "--transport",
                "inproc",
            ][..],
            "--external names agent processes started by hand: it needs --transport ipc",
        ),
        (
            &[
                "--mission",
                &m.name,
                "--external",
                "gatherer:1",
                "--fault",
                "kill gatherer:1 at=10",
            ][..],
            "a fault targets gatherer:1, which is started by hand (--external)",
        ),
    ] {
        let mut c = m.hgmp();
        c.args(["run", "-q"]).args(args);
        let o = watchdog(c, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    m.assert_clean();
}
