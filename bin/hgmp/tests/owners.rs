//! Nobody takes, uses or removes what is another's: a mission's name (two launchers of one
//! name at the same moment: one runs unharmed, the other is refused), an agent's slot (a second
//! process for it is refused, and the mission says it received its message), and a mission's
//! files (what is in the way of a lock is left alone; what a killed launcher and world left is
//! removed by the next mission's start or `hgmp clean`, and their agents leave at once).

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

/// `hgmp run` of mission `name` (in `m`'s runtime folder) with `args`, started now.
fn start(m: &Mission, name: &str, args: &[&str]) -> Child {
    let mut c = m.hgmp();
    c.args(["run", "-q", "--mission", name])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    c.spawn().expect("hgmp run starts")
}

/// The pid of the first live process whose command line has all of `words`.
fn find(words: &[&str]) -> Option<u32> {
    support::processes_naming(words[0])
        .into_iter()
        .find(|p| words.iter().all(|w| p.contains(w)))
        .and_then(|p| p.trim_start_matches("pid ").split(':').next()?.parse().ok())
}

fn kill(pid: u32, sig: &str) {
    Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap();
}

/// Wait until the recording at `path` holds about `ticks` ticks (some 420 bytes each).
fn wait_for_ticks(path: &std::path::Path, ticks: u64) {
    let end = Instant::now() + T;
    while std::fs::metadata(path).map_or(0, |md| md.len()) < 2000 + 420 * ticks {
        assert!(Instant::now() < end, "the mission never ran {ticks} ticks");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn two_launchers_of_one_name_at_once_one_runs_unharmed_the_other_is_refused() {
    let m = Mission::new("owners-race");
    let args = ["--set", "mission.iterations=300"];
    let want = m.path("inproc.json");
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--json"])
        .arg(&want)
        .args(args);
    assert!(watchdog(c, T).status.success());
    let want = std::fs::read_to_string(want).unwrap();
    for round in 0..3 {
        let (a, b) = (m.path("a.json"), m.path("b.json"));
        let start_one = |json: &std::path::Path| {
            let mut c = m.hgmp();
            c.args(["run", "-q", "--mission", &m.name, "--json"])
                .arg(json)
                .args(args)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped());
            c.spawn().expect("hgmp run starts")
        };
        let runs = [start_one(&a), start_one(&b)];
        let outs: Vec<Output> = runs.into_iter().map(|r| wait_with_watchdog(r, T)).collect();
        let codes: Vec<Option<i32>> = outs.iter().map(|o| o.status.code()).collect();
        let (won, lost) = match codes[..] {
            [Some(0), Some(2)] => (&a, &outs[1]),
            [Some(2), Some(0)] => (&b, &outs[0]),
            _ => panic!(
                "round {round}: exit codes {codes:?}\n{}\n{}",
                stderr(&outs[0]),
                stderr(&outs[1])
            ),
        };
        assert!(
            stderr(lost).contains(&format!("mission {} is already running", m.name)),
            "{}",
            stderr(lost)
        );
        assert_eq!(stderr(lost).lines().count(), 1, "{}", stderr(lost));
        assert_eq!(std::fs::read_to_string(won).unwrap(), want, "round {round}");
        for f in [&a, &b] {
            let _ = std::fs::remove_file(f);
        }
        m.assert_clean();
    }
}

#[test]
fn what_is_in_the_way_of_a_missions_lock_is_refused_and_left_alone() {
    let m = Mission::new("owners-fakedir");
    let rt = m.dir.path().join("rt");
    let odd = rt.join(format!("{}.lock", m.name));
    std::fs::create_dir_all(&odd).unwrap();
    std::fs::write(odd.join("precious"), "mine").unwrap();
    for cmd in [&["run", "-q"][..], &["world"][..]] {
        let mut c = m.hgmp();
        c.args(cmd).args(["--mission", &m.name]);
        let o = watchdog(c, T);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("is not a lock file"), "{}", stderr(&o));
        assert!(odd.join("precious").exists(), "{cmd:?} removed the folder");
    }
    let mut c = m.hgmp();
    c.arg("clean");
    assert!(watchdog(c, T).status.success());
    assert!(
        odd.join("precious").exists(),
        "hgmp clean removed the folder"
    );
    std::fs::remove_dir_all(&odd).unwrap();
    m.assert_clean();
}

#[test]
fn a_second_process_for_a_bound_agent_is_refused_and_the_mission_names_it() {
    let m = Mission::new("owners-dup");
    let args = ["--seed", "15", "--set", "mission.iterations=3000"];
    let (want, got) = (m.path("inproc.json"), m.path("ipc.json"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--json"])
        .arg(&want)
        .args(args);
    assert!(watchdog(c, T).status.success());
    let rec = m.path("ipc.hgr");
    let run = start(
        &m,
        &m.name,
        &[
            &args[..],
            &["--json", got.to_str().unwrap(), "--record"],
            &[rec.to_str().unwrap()],
        ]
        .concat(),
    );
    wait_for_ticks(&rec, 20);
    // A second hunter 1: refused at once (not after the mission), naming the first.
    let first = find(&[&m.name, "hunter", "--id 1"]).expect("hunter 1 runs");
    let mut c = m.hgmp();
    c.args(["hunter", "--mission", &m.name, "--id", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let dup = c.spawn().unwrap();
    let dup_pid = dup.id();
    let o = wait_with_watchdog(dup, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "has hunter:1 running in another process already (pid {first})"
        )),
        "{}",
        stderr(&o)
    );
    // A second gatherer too (its request server is the first's), before it joins.
    let gatherer = find(&[&m.name, "gatherer", "--id 0"]).expect("gatherer 0 runs");
    let mut c = m.hgmp();
    c.args(["gatherer", "--mission", &m.name, "--id", "0"]);
    let o = watchdog(c, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "running in another process already (pid {gatherer})"
        )),
        "{}",
        stderr(&o)
    );
    // The mission ran unharmed, and says it refused the second hunter's JOIN, from whom.
    let o = wait_with_watchdog(run, T);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let (mut r, mut w) = (json(&got), json(&want));
    assert_eq!(r["mission"]["invalid_messages"], 1);
    let line = format!(
        "1 invalid message was refused: 1 from a second process for hunter:1 (pid {dup_pid})"
    );
    assert_eq!(r["degraded"], serde_json::json!([line]));
    for v in [&mut r, &mut w] {
        v["mission"]["invalid_messages"] = 0.into();
        v["degraded"] = serde_json::json!([]);
    }
    assert!(r == w, "the mission differs beyond the refused message");
    m.assert_clean();
}

/// A mission of `agents.hunters=24` whose launcher and world are SIGKILLed together while its
/// agents join: they leave at once (their launcher's death signal), not after their join
/// timeout.
fn kill_while_joining(m: &Mission, name: &str) {
    let run = start(m, name, &["--set", "agents.hunters=24"]);
    let launcher = run.id();
    let end = Instant::now() + T;
    let world = loop {
        if find(&[name, "hunter "]).is_some()
            && let Some(w) = find(&[name, " world "])
        {
            break w;
        }
        assert!(Instant::now() < end, "no agent of {name} started");
        std::thread::sleep(Duration::from_millis(1));
    };
    kill(launcher, "-KILL");
    kill(world, "-KILL");
    let _ = wait_with_watchdog(run, T);
    let killed = Instant::now();
    // The join timeout is 20 s: agents that waited for it would be here for most of that.
    while !support::processes_naming(name).is_empty() {
        assert!(
            killed.elapsed() < Duration::from_secs(8),
            "agents live on: {:?}",
            support::processes_naming(name)
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    eprintln!(
        "{name}: every agent gone {:?} after the kill",
        killed.elapsed()
    );
}

#[test]
fn what_a_killed_launcher_and_world_leave_is_removed_and_their_agents_leave_at_once() {
    let m = Mission::new("owners-killed");
    kill_while_joining(&m, &m.name);
    // `hgmp clean` removes what is left, and says so.
    let mut c = m.hgmp();
    c.arg("clean");
    let o = watchdog(c, T);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains(&format!("removed mission {}: ", m.name)),
        "{said}"
    );
    m.assert_clean();
    // The next mission's start, of any name, does it too.
    let other = format!("{}-next", m.name);
    kill_while_joining(&m, &m.name);
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &other,
        "--set",
        "mission.iterations=20",
    ]);
    let o = watchdog(c, T);
    assert!(o.status.success(), "{}", stderr(&o));
    m.assert_clean();
}
