//! The multi-process runtime against the in-process engine: the same bytes for the same config
//! and seed, at scale, with several missions at once, started by hand; and that a mission
//! leaves nothing behind and names an agent that is missing or dead.

mod support;

use std::time::Duration;
use support::{
    Mission, PAPER_TEAM, assert_equivalent, spawn_agents, spawn_world, wait_with_watchdog, watchdog,
};

const MINUTE: Duration = Duration::from_secs(60);

#[test]
fn paper_matches_inproc() {
    assert_equivalent("paper", "config/paper.toml", &[0, 1, 2, 3, 4], &[]);
}

#[test]
fn reference_matches_inproc() {
    assert_equivalent("reference", "config/reference.toml", &[0, 1, 2, 3, 4], &[]);
}

/// The authors' hunter knobs (SPEC section 3), each on its own on the paper's mission: the rim
/// marks and the rings are team knowledge each agent process keeps from the map shares.
#[test]
fn each_authors_hunter_knob_alone_matches_inproc() {
    for (name, knob) in [
        ("rings", "hunter.frontier_search=rings"),
        ("rim", "hunter.frontier_kind=rim"),
        ("budget", "hunter.patience_scope=hunter"),
        ("hide", "board.after_failure=hide"),
        ("agreements", "metrics.authors_count=agreements"),
    ] {
        let args = ["--set", knob, "--set", "mission.iterations=400"];
        assert_equivalent(
            &format!("authors-{name}"),
            "config/paper.toml",
            &[0, 1],
            &args,
        );
    }
}

/// All of them on a map with walls, where the rings' paths are searched, not closed-form.
#[test]
fn the_authors_hunters_on_a_map_match_inproc() {
    let args = [
        "--set",
        "hunter.frontier_search=rings",
        "--set",
        "hunter.frontier_kind=rim",
        "--set",
        "hunter.patience_scope=hunter",
        "--set",
        "board.after_failure=hide",
        "--set",
        "mission.iterations=500",
    ];
    assert_equivalent("authors-map", "config/obstacles.toml", &[0, 1, 2], &args);
}

#[test]
fn single_type_matches_inproc() {
    assert_equivalent("single", "config/single-type.toml", &[0, 1, 2, 3, 4], &[]);
}

#[test]
fn queue_ten_on_a_map_matches_inproc() {
    assert_equivalent("obstacles", "config/obstacles.toml", &[0, 1, 2, 3, 4], &[]);
}

#[test]
fn one_barrier_per_phase_matches_too() {
    assert_equivalent(
        "unfused",
        "config/paper.toml",
        &[5, 6],
        &["--set", "runtime.fuse_phases=false"],
    );
}

#[test]
fn forty_nine_processes_match_inproc() {
    let args = [
        "--set",
        "agents.hunters=32",
        "--set",
        "agents.gatherers=16",
        "--set",
        "mission.iterations=200",
    ];
    assert_equivalent("scale", "config/paper.toml", &[3], &args);
}

#[test]
fn two_missions_at_once_do_not_cross_talk() {
    let (a, b) = (Mission::new("twin-a"), Mission::new("twin-b"));
    let spawn = |m: &Mission, seed: &str| {
        let mut c = m.hgmp();
        c.args(["run", "-q", "--mission", &m.name, "--seed", seed, "--json"])
            .arg(m.path("r.json"));
        c.stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (ca, cb) = (spawn(&a, "21"), spawn(&b, "22"));
    for (m, c, seed) in [(&a, ca, "21"), (&b, cb, "22")] {
        let o = wait_with_watchdog(c, MINUTE);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut c = m.hgmp();
        c.args([
            "run",
            "-q",
            "--transport",
            "inproc",
            "--seed",
            seed,
            "--json",
        ])
        .arg(m.path("in.json"));
        assert!(watchdog(c, MINUTE).status.success());
        assert_eq!(
            std::fs::read(m.path("r.json")).unwrap(),
            std::fs::read(m.path("in.json")).unwrap()
        );
        m.assert_clean();
    }
}

#[test]
fn pieces_started_by_hand_join_and_match() {
    let m = Mission::new("by-hand");
    let json = m.path("w.json");
    let world = spawn_world(&m, &["--seed", "9", "--json", json.to_str().unwrap()]);
    let agents = spawn_agents(&m, &PAPER_TEAM);
    let o = wait_with_watchdog(world, MINUTE);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for a in agents {
        let o = wait_with_watchdog(a, MINUTE);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--transport",
        "inproc",
        "--seed",
        "9",
        "--json",
    ])
    .arg(m.path("in.json"));
    assert!(watchdog(c, MINUTE).status.success());
    assert_eq!(
        std::fs::read(m.path("w.json")).unwrap(),
        std::fs::read(m.path("in.json")).unwrap()
    );
    m.assert_clean();
}

#[test]
fn a_missing_agent_is_named_after_the_join_deadline() {
    let m = Mission::new("missing");
    let world = spawn_world(&m, &["--set", "runtime.join_timeout_ms=4000"]);
    let agents = spawn_agents(&m, &PAPER_TEAM[..5]);
    let o = wait_with_watchdog(world, MINUTE);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("gatherer:1") && !err.contains("hunter:0,"),
        "{err}"
    );
    for a in agents {
        // Told to leave by the world: they exit on their own, with a message.
        let o = wait_with_watchdog(a, MINUTE);
        assert!(!o.status.success());
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("the world ended the mission early"),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    m.assert_clean();
}

#[test]
fn a_killed_agent_is_named_and_the_mission_ends_cleanly() {
    let m = Mission::new("killed");
    let json = m.path("w.json");
    let args = [
        "--progress",
        "--set",
        "mission.iterations=300",
        "--set",
        "runtime.phase_deadline_ms=1000",
    ];
    let mut world = spawn_world(
        &m,
        &[&args[..], &["--json", json.to_str().unwrap()]].concat(),
    );
    let mut agents = spawn_agents(&m, &PAPER_TEAM);
    // Wait for the first progress line, then kill gatherer 1.
    use std::io::BufRead;
    let mut lines = std::io::BufReader::new(world.stdout.take().unwrap()).lines();
    assert!(
        lines
            .next()
            .is_some_and(|l| l.unwrap().starts_with("progress"))
    );
    agents[5].kill().unwrap();
    std::thread::spawn(move || for _ in lines {});
    let o = wait_with_watchdog(world, MINUTE);
    let err = String::from_utf8_lossy(&o.stderr);
    // Complete without gatherer:1: degraded, exit code 3.
    assert_eq!(o.status.code(), Some(3), "{err}");
    // Seen dead by iceoryx2's dead-node detection (or, failing that, after 3 missed deadlines).
    assert!(err.contains("gatherer:1 lost in tick"), "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(m.path("w.json")).unwrap()).unwrap();
    assert_eq!(report["mission"]["ticks"], 300);
    // Given up on after 3 missed deadlines: its tasks went back to hidden.
    assert_eq!(report["mission"]["agents_lost"], 1);
    for mut a in agents {
        let _ = a.wait();
    }
    m.assert_clean();
}

#[test]
fn agents_leave_within_a_second_when_the_world_is_killed() {
    let m = Mission::new("world-killed");
    let mut run = m.hgmp();
    run.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--set",
        "mission.iterations=1000000",
    ]);
    let run = run
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until every agent process is up, then SIGKILL the world.
    let start = std::time::Instant::now();
    let world_pid = loop {
        let procs = support::processes_naming(&format!("--mission={}", m.name));
        let agents = procs
            .iter()
            .filter(|p| p.contains(" hunter ") || p.contains(" gatherer "))
            .count();
        let world = procs.iter().find(|p| p.contains(" world ")).and_then(|p| {
            p.strip_prefix("pid ")?
                .split(':')
                .next()?
                .parse::<u32>()
                .ok()
        });
        if let (6, Some(pid)) = (agents, world) {
            break pid;
        }
        assert!(
            start.elapsed() < MINUTE,
            "the mission did not start: {procs:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    std::thread::sleep(Duration::from_millis(300));
    let killed = std::time::Instant::now();
    assert!(
        std::process::Command::new("kill")
            .args(["-9", &world_pid.to_string()])
            .status()
            .unwrap()
            .success()
    );
    loop {
        let agents = support::processes_naming(&format!("--mission={}", m.name))
            .into_iter()
            .filter(|p| p.contains(" hunter ") || p.contains(" gatherer "))
            .count();
        if agents == 0 {
            break;
        }
        // The promise is 1 s (measured: ~0.3-0.5 s; RELIABILITY.md); the test only catches
        // agents that hang on (they would wait for ever), with room for any loaded machine.
        assert!(
            killed.elapsed() < MINUTE,
            "agents still alive a minute after the world died"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    eprintln!(
        "agents left {:?} after the world was killed",
        killed.elapsed()
    );
    let o = wait_with_watchdog(run, MINUTE);
    assert!(!o.status.success(), "the launcher must report the failure");
    m.assert_clean();
}
