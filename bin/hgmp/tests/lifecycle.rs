//! A mission never lies about itself (issue 11): whatever is killed, stopped or started beside
//! it, and when, it either gives the in-process result with exit code 0, or it says how it
//! differs (exit code 1 or 3, `complete`, `degraded`, the agents lost and when), and nothing
//! keeps running or is left behind. Each test is one hole found by attacking the runtime.

mod support;

use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use support::{Mission, PAPER_TEAM, spawn_agents, spawn_world, wait_with_watchdog, watchdog};

const T: Duration = Duration::from_secs(120);

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The in-process report and digests of a mission with `args`.
fn inproc(m: &Mission, args: &[&str]) -> (String, String) {
    let (j, d) = (m.path("inproc.json"), m.path("inproc.digests"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc"])
        .args(args)
        .arg("--json")
        .arg(&j)
        .arg("--digests")
        .arg(&d);
    let o = watchdog(c, T);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (read(&j), read(&d))
}

/// `hgmp run` of this mission with `args`, its report, digests and recording (`ipc.hgr`, which
/// tells how far it is: [`wait_for_ticks`]) in the mission's folder.
fn start_run(m: &Mission, args: &[&str]) -> Child {
    let mut c = m.hgmp();
    c.args(["run", "-q", "--mission", &m.name])
        .args(args)
        .arg("--record")
        .arg(m.path("ipc.hgr"))
        .arg("--json")
        .arg(m.path("ipc.json"))
        .arg("--digests")
        .arg(m.path("ipc.digests"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    c.spawn().expect("hgmp run starts")
}

/// The pid of the first live process of this mission whose command line has all of `words`.
fn find(m: &Mission, words: &[&str]) -> Option<u32> {
    support::processes_naming(&m.name)
        .into_iter()
        .find(|p| words.iter().all(|w| p.contains(w)))
        .and_then(|p| p.trim_start_matches("pid ").split(':').next()?.parse().ok())
}

/// Wait for such a process, at most `within`; `run` (the launcher) must not end meanwhile.
fn wait_for(m: &Mission, words: &[&str], within: Duration, run: &mut Child) -> u32 {
    let end = Instant::now() + within;
    loop {
        if let Some(pid) = find(m, words) {
            return pid;
        }
        if let Some(status) = run.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = run.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut err);
            }
            panic!("the mission ended ({status}) before a process {words:?} was seen: {err}");
        }
        assert!(Instant::now() < end, "no process {words:?} of {}", m.name);
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn signal(pid: u32, sig: &str) {
    Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap();
}

/// Wait until the mission's recording has `ticks` frames or so (about 420 bytes each).
fn wait_for_ticks(m: &Mission, ticks: u64) {
    let end = Instant::now() + T;
    while std::fs::metadata(m.path("ipc.hgr")).map_or(0, |md| md.len()) < 2000 + 420 * ticks {
        assert!(Instant::now() < end, "the mission never ran {ticks} ticks");
        std::thread::sleep(Duration::from_millis(10));
    }
}

const SHORT: [&str; 2] = ["--set", "mission.iterations=300"];

#[test]
fn an_agent_killed_before_it_joins_is_restarted_and_the_mission_is_unchanged() {
    let m = Mission::new("kill-before-join");
    let want = inproc(&m, &SHORT);
    let start = Instant::now();
    let long_join = ["--set", "runtime.join_timeout_ms=120000"];
    let mut run = start_run(
        &m,
        &[&SHORT[..], &long_join[..], &["--restart", "on-failure"]].concat(),
    );
    let pid = wait_for(&m, &["hunter", "--id 1"], T, &mut run);
    signal(pid, "-KILL");
    let o = wait_with_watchdog(run, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert_eq!(read(&m.path("ipc.json")), want.0);
    assert_eq!(read(&m.path("ipc.digests")), want.1);
    // Restarted, not waited for until the join deadline (two minutes here).
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{:?}",
        start.elapsed()
    );
    m.assert_clean();
}

#[test]
fn an_agent_killed_before_it_joins_without_restarts_stops_the_mission_at_once() {
    let m = Mission::new("kill-before-join-never");
    let start = Instant::now();
    let long_join = ["--set", "runtime.join_timeout_ms=120000"];
    let mut run = start_run(&m, &[&SHORT[..], &long_join[..]].concat());
    let pid = wait_for(&m, &["gatherer", "--id 0"], T, &mut run);
    signal(pid, "-KILL");
    let o = wait_with_watchdog(run, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("gatherer:0 died before the mission started"),
        "{stderr}"
    );
    // At once, not at the join deadline (two minutes here).
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{:?}",
        start.elapsed()
    );
    // Said once, by the launcher.
    assert_eq!(stderr.matches("error:").count(), 1, "{stderr}");
    m.assert_clean();
}

#[test]
fn an_agent_dead_right_after_its_join_frees_its_slot_for_the_next() {
    // By hand: the world, an agent that dies right after its JOIN, then the five others and
    // its replacement. The replacement's JOIN must be taken (the first process is dead).
    let m = Mission::new("exit-after-join");
    let want = inproc(&m, &SHORT);
    let (j, d) = (m.path("ipc.json"), m.path("ipc.digests"));
    let world = spawn_world(
        &m,
        &[
            "--set",
            "mission.iterations=300",
            "--json",
            j.to_str().unwrap(),
            "--digests",
            d.to_str().unwrap(),
        ],
    );
    let mut c = m.hgmp();
    c.args([
        "gatherer",
        "--mission",
        &m.name,
        "--id",
        "1",
        "--exit-after-join",
    ]);
    let o = watchdog(c, T);
    assert_eq!(o.status.code(), Some(9));
    let agents = spawn_agents(&m, &PAPER_TEAM);
    let o = wait_with_watchdog(world, T);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for a in agents {
        assert!(wait_with_watchdog(a, T).status.success());
    }
    assert_eq!(read(&j), want.0);
    assert_eq!(read(&d), want.1);
    m.assert_clean();
}

#[test]
fn joined_agents_wait_for_a_world_that_waits_for_a_late_join() {
    // The joined agents hear nothing for longer than runtime.world_timeout_ms while the world
    // waits for the last agent: they must not leave a world that is alive.
    let m = Mission::new("late-join");
    let args = [
        "--set",
        "mission.iterations=200",
        "--set",
        "runtime.world_timeout_ms=300",
    ];
    let want = inproc(&m, &args);
    let (j, d) = (m.path("ipc.json"), m.path("ipc.digests"));
    let mut world_args = args.to_vec();
    world_args.extend([
        "--json",
        j.to_str().unwrap(),
        "--digests",
        d.to_str().unwrap(),
    ]);
    let world = spawn_world(&m, &world_args);
    let mut agents = spawn_agents(&m, &PAPER_TEAM[..5]);
    std::thread::sleep(Duration::from_millis(1500));
    agents.extend(spawn_agents(&m, &PAPER_TEAM[5..]));
    let o = wait_with_watchdog(world, T);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for a in agents {
        let o = wait_with_watchdog(a, T);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(read(&j), want.0);
    assert_eq!(read(&d), want.1);
    m.assert_clean();
}

#[test]
fn a_large_team_that_takes_long_to_join_runs_whole() {
    // 72 agent processes take seconds to start on two cores, longer than the agents' 1 s
    // world timeout: none may leave, and the report is the in-process one.
    let m = Mission::new("large-join");
    let args = [
        "--seed",
        "9",
        "--set",
        "agents.hunters=48",
        "--set",
        "agents.gatherers=24",
        "--set",
        "tasks.count=100",
        "--set",
        "mission.iterations=30",
        "--set",
        "runtime.world_timeout_ms=1000",
    ];
    let want = inproc(&m, &args);
    let o = wait_with_watchdog(start_run(&m, &args), Duration::from_secs(300));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(&m.path("ipc.json")), want.0);
    assert_eq!(read(&m.path("ipc.digests")), want.1);
    m.assert_clean();
}

#[test]
fn a_killed_launcher_takes_its_mission_with_it() {
    let m = Mission::new("launcher-killed");
    let run = start_run(&m, &["--set", "mission.iterations=1000000"]);
    wait_for_ticks(&m, 60);
    let killed = Instant::now();
    signal(run.id(), "-KILL");
    let _ = wait_with_watchdog(run, T);
    // The world and its agents end within a second or so (else they would run a million
    // ticks), leaving only what the user asked for.
    while !support::processes_naming(&m.name).is_empty() {
        assert!(
            killed.elapsed() < Duration::from_secs(60),
            "still running: {:?}",
            support::processes_naming(&m.name)
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let r = json(&m.path("ipc.json"));
    assert_eq!(r["complete"], false);
    let why = r["degraded"][0].as_str().unwrap();
    assert!(why.contains("the launcher is gone"), "{why}");
    assert!(m.path("ipc.digests").exists());
    m.assert_clean();
}

#[test]
fn a_world_stopped_longer_than_the_agents_timeout_resumes_unchanged() {
    let m = Mission::new("world-stopped");
    let args = [
        "--set",
        "mission.iterations=2000",
        "--set",
        "runtime.world_timeout_ms=300",
    ];
    let want = inproc(&m, &args);
    let mut run = start_run(&m, &args);
    wait_for_ticks(&m, 20);
    let world = wait_for(&m, &[" world "], T, &mut run);
    signal(world, "-STOP");
    std::thread::sleep(Duration::from_millis(1500));
    signal(world, "-CONT");
    let o = wait_with_watchdog(run, T);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(&m.path("ipc.json")), want.0);
    assert_eq!(read(&m.path("ipc.digests")), want.1);
    m.assert_clean();
}

#[test]
fn a_mission_that_loses_every_agent_is_not_complete() {
    let m = Mission::new("all-lost");
    let args = [
        "--set",
        "agents.hunters=1",
        "--set",
        "agents.gatherers=1",
        "--set",
        "mission.iterations=1000000",
    ];
    let mut run = start_run(&m, &args);
    wait_for_ticks(&m, 20);
    for words in [["hunter", "--id 0"], ["gatherer", "--id 0"]] {
        signal(wait_for(&m, &words, T, &mut run), "-KILL");
    }
    let o = wait_with_watchdog(run, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let r = json(&m.path("ipc.json"));
    assert_eq!(r["complete"], false);
    let degraded: Vec<&str> = r["degraded"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap())
        .collect();
    assert!(degraded[0].contains("every agent was lost"), "{degraded:?}");
    assert!(stderr.contains("every agent was lost"), "{stderr}");
    for a in r["agents"].as_array().unwrap() {
        assert_eq!(a["alive"], false, "{a}");
        assert!(a["lost_at"].as_u64().is_some(), "{a}");
    }
    assert_eq!(r["tasks"]["lost"], 0);
    m.assert_clean();
}

#[test]
fn a_second_mission_of_a_running_name_is_refused_and_harms_nothing() {
    let m = Mission::new("same-name");
    let args = ["--set", "mission.iterations=3000"];
    let want = inproc(&m, &args);
    let mut run = start_run(&m, &args);
    wait_for_ticks(&m, 10);
    let world = wait_for(&m, &[" world "], T, &mut run);
    for cmd in [&["run", "-q"][..], &["world"][..]] {
        let mut c = m.hgmp();
        c.args(cmd).args(["--mission", &m.name]);
        let o = watchdog(c, T);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {stderr}");
        assert!(
            stderr.contains(&format!("is already running (its world is pid {world})")),
            "{stderr}"
        );
    }
    let o = wait_with_watchdog(run, T);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(&m.path("ipc.json")), want.0);
    assert_eq!(read(&m.path("ipc.digests")), want.1);
    m.assert_clean();
}

#[test]
fn an_agent_killed_from_outside_is_named_in_the_report_and_the_exit_code() {
    let m = Mission::new("outside-kill");
    let mut run = start_run(&m, &["--set", "mission.iterations=400"]);
    wait_for_ticks(&m, 30);
    signal(wait_for(&m, &["gatherer", "--id 1"], T, &mut run), "-KILL");
    let o = wait_with_watchdog(run, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("may differ from the in-process run"),
        "{stderr}"
    );
    let r = json(&m.path("ipc.json"));
    assert_eq!(r["complete"], true);
    let g1 = r["agents"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["role"] == "gatherer" && a["id"] == 1)
        .unwrap();
    assert_eq!(g1["alive"], false);
    let lost_at = g1["lost_at"].as_u64().unwrap();
    let degraded = r["degraded"][0].as_str().unwrap();
    assert!(
        degraded.starts_with(&format!("gatherer:1 lost in tick {lost_at}")),
        "{degraded}"
    );
    assert_eq!(r["faults"]["detected"], 1);
    assert_eq!(r["tasks"]["lost"], 0);
    assert_eq!(r["tasks"]["duplicated"], 0);
    m.assert_clean();
}

#[test]
fn sigterm_to_the_launcher_ends_the_mission_promptly() {
    let m = Mission::new("sigterm");
    // Deadlines of ten minutes: a launcher or world that waited for one would not stop in time.
    let run = start_run(
        &m,
        &[
            "--set",
            "mission.iterations=1000000",
            "--set",
            "runtime.phase_deadline_ms=600000",
            "--set",
            "runtime.world_timeout_ms=600000",
        ],
    );
    wait_for_ticks(&m, 30);
    let sent = Instant::now();
    signal(run.id(), "-TERM");
    let o = wait_with_watchdog(run, T);
    let took = sent.elapsed();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: interrupted by a signal after "),
        "{stderr}"
    );
    // The figure (about 0.1 s on an idle machine) is in RELIABILITY.md; this catches a
    // launcher or world that waits for a deadline instead of stopping.
    assert!(took < Duration::from_secs(60), "took {took:?}");
    eprintln!("SIGTERM to the launcher: all gone after {took:?}");
    let r = json(&m.path("ipc.json"));
    assert_eq!(r["complete"], false);
    m.assert_clean();
}

#[test]
fn a_long_runtime_path_runs_because_iceoryx2s_sockets_are_in_dev_shm() {
    // iceoryx2's event sockets once lived under the mission's runtime directory, where a long
    // path failed deep inside (`ResourceCreationFailed`): they are in /dev/shm now, named by
    // the mission's prefix, so a name this long runs and leaves nothing behind.
    let m = Mission::new("long-path");
    let long = format!(
        "a-mission-name-that-is-long-but-valid-{}",
        std::process::id()
    );
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &long,
        "--set",
        "mission.iterations=20",
    ]);
    let o = watchdog(c, T);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let leftover = hgmp_ipc::MissionEnv::in_root(&long, &m.dir.path().join("rt"))
        .expect("a valid mission")
        .leftovers();
    assert!(leftover.is_empty(), "{leftover:?}");
    m.assert_clean();
}
