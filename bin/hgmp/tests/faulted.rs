//! Faults as events of the model, the same bytes in both transports (docs/model.md, "Faults"):
//! the chaos scenario and random fault schedules, several seeds, in-process and as processes,
//! give the same report, per-tick digests and recording (but for the header's transport), and
//! end with exit code 0; an agent killed from outside is named (exit 3), and the recording of
//! that mission verifies to its end and becomes a planned case that runs in-process.

mod support;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::{Mission, wait_with_watchdog, watchdog};

const T: Duration = Duration::from_secs(240);

/// What a run left: its report, digests and recording, and its exit code.
struct Ran {
    json: String,
    digests: String,
    record: Vec<u8>,
    code: Option<i32>,
    stderr: String,
}

fn run(m: &Mission, transport: &str, args: &[&str]) -> Ran {
    let (j, d, r) = (
        m.path(&format!("{transport}.json")),
        m.path(&format!("{transport}.digests")),
        m.path(&format!("{transport}.hgr")),
    );
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", transport, "--mission", &m.name])
        .args(args)
        .arg("--json")
        .arg(&j)
        .arg("--digests")
        .arg(&d)
        .arg("--record")
        .arg(&r);
    let o = watchdog(c, T);
    Ran {
        json: std::fs::read_to_string(&j).unwrap_or_default(),
        digests: std::fs::read_to_string(&d).unwrap_or_default(),
        record: std::fs::read(&r).unwrap_or_default(),
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// A recording's bytes after its header record (whose only difference between the transports
/// is the name of the transport).
fn after_header(rec: &[u8]) -> &[u8] {
    let len = u32::from_le_bytes(rec[12..16].try_into().unwrap()) as usize;
    &rec[12 + 8 + len..]
}

/// Both transports give the same bytes, exit code 0, and leave nothing.
fn assert_same(m: &Mission, what: &str, args: &[&str]) {
    let inproc = run(m, "inproc", args);
    let ipc = run(m, "ipc", args);
    for r in [&inproc, &ipc] {
        assert_eq!(
            r.code,
            Some(0),
            "{what}: planned faults are no degradation: {}",
            r.stderr
        );
    }
    assert!(!inproc.json.is_empty() && !inproc.digests.is_empty());
    let first = inproc
        .digests
        .lines()
        .zip(ipc.digests.lines())
        .position(|(a, b)| a != b);
    assert_eq!(first, None, "{what}: the digests differ first at this tick");
    assert_eq!(inproc.digests, ipc.digests, "{what}: digests");
    assert!(inproc.json == ipc.json, "{what}: the reports differ");
    assert!(
        after_header(&inproc.record) == after_header(&ipc.record),
        "{what}: the recordings differ"
    );
    m.assert_clean();
}

#[test]
fn chaos_is_the_same_mission_in_both_transports() {
    let m = Mission::new("faulted-chaos");
    for seed in ["0", "5", "11"] {
        let args = ["--config", "config/scenarios/chaos.toml", "--seed", seed];
        assert_same(&m, &format!("chaos seed {seed}"), &args);
    }
}

/// A pseudo-random generator for the schedules (splitmix64).
struct Draw(u64);

impl Draw {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }
}

/// A random fault schedule of the paper's team over `ticks` ticks: `--fault` texts.
fn random_faults(draw: &mut Draw, ticks: u64) -> Vec<String> {
    let targets = [
        "random",
        "hunter",
        "gatherer",
        "hunter:0",
        "hunter:3",
        "gatherer:0",
        "gatherer:1",
    ];
    let phases = ["observe", "announce", "ready", "negotiate", "move", "end"];
    (0..2 + draw.below(4))
        .map(|_| {
            let target = targets[draw.below(targets.len() as u64) as usize];
            let when = if draw.below(2) == 0 {
                format!("at={}", 1 + draw.below(ticks - 1))
            } else {
                format!("every={}", 20 + draw.below(60))
            };
            match draw.below(6) {
                0 | 1 => format!(
                    "kill {target} {when} phase={}",
                    phases[draw.below(6) as usize]
                ),
                2 => format!("crash {target} {when}"),
                3 => format!("stop {target} {when} duration={}", 1 + draw.below(15)),
                4 => format!("silence {target} {when} duration={}", 1 + draw.below(15)),
                _ => format!("rejoin {target} {when}"),
            }
        })
        .collect()
}

#[test]
fn random_schedules_are_the_same_mission_in_both_transports() {
    let m = Mission::new("faulted-random");
    let mut draw = Draw(0x00fa_0175);
    for case in 0..4 {
        let seed = draw.below(1000).to_string();
        let ticks = 250;
        let mut args: Vec<String> = [
            "--config",
            "config/paper.toml",
            "--seed",
            &seed,
            "--set",
            &format!("mission.iterations={ticks}"),
            // Deadlines are for the unplanned: a planned fault never waits for one.
            "--set",
            "runtime.phase_deadline_ms=2000",
        ]
        .map(String::from)
        .to_vec();
        for f in random_faults(&mut draw, ticks) {
            args.extend(["--fault".to_owned(), f]);
        }
        if draw.below(3) > 0 {
            args.extend(["--restart".to_owned(), "on-failure".to_owned()]);
            args.extend([
                "--set".to_owned(),
                format!("mission.recovery_window={}", draw.below(25)),
            ]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_same(&m, &format!("case {case}: {args:?}"), &args);
    }
}

#[test]
fn a_team_lost_by_plan_alone_plays_to_the_end_in_both_transports() {
    let m = Mission::new("faulted-all");
    let mut args = vec![
        "--config",
        "config/paper.toml",
        "--set",
        "mission.iterations=200",
    ];
    // The paper's team: four hunters and two gatherers, none restarted (the default policy).
    for fault in [
        "kill hunter:0 at=60",
        "kill hunter:1 at=60",
        "kill hunter:2 at=70",
        "kill hunter:3 at=70",
        "kill gatherer:0 at=80",
        "kill gatherer:1 at=80 phase=move",
    ] {
        args.extend(["--fault", fault]);
    }
    assert_same(&m, "every agent killed by plan, no restart", &args);
}

/// The pid of the live process of `m` whose command line has all of `words`.
fn find(m: &Mission, words: &[&str]) -> Option<u32> {
    support::processes_naming(&m.name)
        .into_iter()
        .find(|p| words.iter().all(|w| p.contains(w)))
        .and_then(|p| p.trim_start_matches("pid ").split(':').next()?.parse().ok())
}

#[test]
fn an_outside_kill_is_named_and_its_recording_replays_to_its_end() {
    outside_kill("faulted-outside", &[]);
}

/// As on the perfect network; here the messages' fates are drawn and a gatherer's claims go to
/// the notary, and the re-simulated report (its message counts too) is the recorded one.
#[test]
fn an_outside_kill_on_an_imperfect_network_replays_to_the_same_report() {
    outside_kill(
        "faulted-outside-lossy",
        &[
            "--set",
            "comms.latency_to_hunter=1",
            "--set",
            "comms.loss=0.1",
        ],
    );
}

/// Kill gatherer 1 of a paced mission run as processes (with `network`'s settings) from
/// outside: it is named, the recording verifies to its end, report included, and its events
/// as a planned case are the same mission in-process.
fn outside_kill(name: &str, network: &[&str]) {
    let m = Mission::new(name);
    let (j, d, r) = (m.path("o.json"), m.path("o.digests"), m.path("o.hgr"));
    let mut c = m.hgmp();
    // Paced (3 ms a tick at least), so that the kill lands mid-mission.
    c.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--seed",
        "4",
        "--pace-ms",
        "3",
    ])
    .args(["--set", "mission.iterations=600", "--restart", "on-failure"])
    .args(network)
    .arg("--json")
    .arg(&j)
    .arg("--digests")
    .arg(&d)
    .arg("--record")
    .arg(&r)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    let child = c.spawn().unwrap();
    // Mid-mission: the join takes some 100-300 ms, the mission at least 1.8 s.
    let t0 = Instant::now();
    let mut killed = false;
    while t0.elapsed() < Duration::from_secs(10) && !killed {
        if t0.elapsed() > Duration::from_millis(800)
            && let Some(pid) = find(&m, &["gatherer", "--id 1"])
        {
            let mut kill = Command::new("kill");
            killed = kill
                .args(["-KILL", &pid.to_string()])
                .status()
                .unwrap()
                .success();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(killed, "no gatherer:1 process to kill");
    let o = wait_with_watchdog(child, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let degraded = report["degraded"].as_array().unwrap();
    assert_eq!(o.status.code(), Some(3), "an unplanned loss: {stderr}");
    assert!(
        degraded
            .iter()
            .any(|l| l.as_str().unwrap().starts_with("gatherer:1 lost in tick ")),
        "{degraded:?}"
    );
    // A re-simulation plays the loss, where in its tick it came, and the restart.
    let mut c = m.hgmp();
    c.args(["replay", "--verify"]).arg(&r);
    let v = watchdog(c, T);
    let out = String::from_utf8_lossy(&v.stdout);
    assert!(
        v.status.success() && out.contains("ticks match the re-simulation"),
        "{out}{}",
        String::from_utf8_lossy(&v.stderr)
    );
    // What happened, as a planned case: the same mission in-process, exit code 0.
    let faults = m.path("f.toml");
    let mut c = m.hgmp();
    c.arg("replay").arg(&r).arg("--faults-out").arg(&faults);
    assert!(watchdog(c, T).status.success());
    let d2 = m.path("f.digests");
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--config"])
        .arg(&faults)
        .arg("--digests")
        .arg(&d2);
    let again = watchdog(c, T);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    // A kill that landed after the gatherer answered some of a hunter's requests of a tick,
    // not all: no fault of a plan says that (the recording does, and verified above).
    if std::fs::read_to_string(&faults)
        .unwrap()
        .contains(hgmp_record::faults_out::NOT_EXACT)
    {
        eprintln!("{name}: the kill landed mid-negotiation: the planned case is not compared");
    } else {
        assert_eq!(
            std::fs::read_to_string(&d).unwrap(),
            std::fs::read_to_string(&d2).unwrap(),
            "the planned case is the mission that was killed from outside"
        );
    }
    m.assert_clean();
}

/// A gatherer process (started by hand, `--external`) that dies in the middle of a
/// negotiation, after it answered one request of a tick and before the next
/// (`--crash-after-answers 1`): the recording says what it answered each hunter first, and
/// re-simulates (`hgmp replay --verify`) to the same frames and report.
fn killed_mid_negotiation(name: &str, network: &[&str]) {
    let m = Mission::new(name);
    let (j, r) = (m.path("a.json"), m.path("a.hgr"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--mission", &m.name, "--seed", "4"])
        .args([
            "--external",
            "gatherer:1",
            "--set",
            "mission.iterations=300",
        ])
        .args(network)
        .arg("--json")
        .arg(&j)
        .arg("--record")
        .arg(&r)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let run = c.spawn().unwrap();
    let mut g = m.hgmp();
    g.args(["gatherer", "--mission", &m.name, "--id", "1"])
        .args(["--crash-after-answers", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let gatherer = g.spawn().unwrap();
    let o = wait_with_watchdog(run, T);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let g = wait_with_watchdog(gatherer, T);
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(g.status.signal(), Some(9), "the gatherer killed itself");
    assert_eq!(o.status.code(), Some(3), "an unplanned loss: {stderr}");
    let rec = hgmp_record::Recording::read(&std::fs::read(&r).unwrap()).unwrap();
    let answered: Vec<_> = rec
        .frames
        .iter()
        .flat_map(|f| &f.events)
        .filter(|e| matches!(e, hgmp_record::format::EventRec::Answered { .. }))
        .collect();
    assert!(!answered.is_empty(), "a hunter's request went unanswered");
    let mut c = m.hgmp();
    c.args(["replay", "--verify"]).arg(&r);
    let v = watchdog(c, T);
    let out = String::from_utf8_lossy(&v.stdout);
    assert!(
        v.status.success() && out.contains("ticks match the re-simulation, and so does the report"),
        "{answered:?}\n{out}{}",
        String::from_utf8_lossy(&v.stderr)
    );
    m.assert_clean();
}

#[test]
fn a_gatherer_killed_mid_negotiation_replays_what_it_answered() {
    killed_mid_negotiation("faulted-answered", &[]);
}

#[test]
fn a_gatherer_killed_mid_negotiation_on_an_imperfect_network_replays_what_it_answered() {
    killed_mid_negotiation(
        "faulted-answered-lossy",
        &[
            "--set",
            "comms.latency_to_hunter=1",
            "--set",
            "comms.loss=0.1",
        ],
    );
}
