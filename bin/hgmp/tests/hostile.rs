//! A multi-process mission under attack: a hostile node (`hgmp_ipc::hostile`) joins the
//! mission's services and sends forged, stale, malformed and flooding traffic the whole time.
//! The honest mission must end with the very same per-tick digests and report as the same
//! mission in-process (the count of refused messages aside), count what it refused, and leave
//! nothing behind.

mod support;

use hgmp_ipc::MissionEnv;
use hgmp_ipc::hostile::{Hostile, Options, Stats};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use support::{Mission, PAPER_TEAM, repo, spawn_agents, spawn_world, wait_with_watchdog, watchdog};

const MINUTE: Duration = Duration::from_secs(60);
const SEED: &str = "11";
const ARGS: [&str; 6] = [
    "--config",
    "config/paper.toml",
    "--seed",
    SEED,
    "--set",
    "mission.iterations=150",
];

/// A report without its count of refused messages and its `degraded` lines (the attack adds
/// to them, nothing else may change), that count and those lines.
fn masked(json: &str) -> (serde_json::Value, u64, Vec<String>) {
    let mut v: serde_json::Value = serde_json::from_str(json).expect("a JSON report");
    let invalid = v["mission"]
        .as_object_mut()
        .and_then(|m| m.remove("invalid_messages"))
        .and_then(|x| x.as_u64())
        .expect("mission.invalid_messages");
    let degraded = v
        .as_object_mut()
        .and_then(|r| r.remove("degraded"))
        .and_then(|d| serde_json::from_value(d).ok())
        .expect("degraded");
    (v, invalid, degraded)
}

/// The mission in-process: its report and digests; every tick's state keeps the invariant.
fn inproc(m: &Mission) -> (String, String) {
    let (json, dig) = (m.path("in.json"), m.path("in.digests"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc"])
        .args(ARGS)
        .arg("--json")
        .arg(&json)
        .arg("--digests")
        .arg(&dig);
    let o = watchdog(c, MINUTE);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same mission here, checking the task-state invariant after every tick: equal digests
    // below mean the attacked mission went through these very states.
    let text = std::fs::read_to_string(repo().join("config/paper.toml")).unwrap();
    let mission = hgmp_config::parse_mission(
        &text,
        &repo().join("config"),
        &[
            "mission.iterations=150".into(),
            format!("mission.seed={SEED}"),
        ],
    )
    .expect("the paper's config");
    let mut digests = String::new();
    hgmp_engine::run_inproc_observed(&mission.params, |w| {
        w.check_invariant().expect("the task-state invariant");
        digests.push_str(&hgmp_engine::digest_line(w));
    })
    .expect("an in-process mission");
    let dig = std::fs::read_to_string(dig).unwrap();
    assert_eq!(digests, dig, "the invariant check ran another mission");
    (std::fs::read_to_string(json).unwrap(), dig)
}

/// The mission as processes started by hand, with the hostile node attached before the agents
/// start when `attack` is set. Returns report, digests, stats and the world's run time.
fn processes(m: &Mission, attack: bool) -> (String, String, Option<Stats>, Duration) {
    let (json, dig) = (m.path("w.json"), m.path("w.digests"));
    let world = spawn_world(
        m,
        &[
            &ARGS[..],
            &[
                "--json",
                json.to_str().unwrap(),
                "--digests",
                dig.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    let stop = Arc::new(AtomicBool::new(false));
    let hostile = attack.then(|| {
        let env = MissionEnv::in_root(&m.name, &m.dir.path().join("rt")).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let stop = stop.clone();
        let t = std::thread::spawn(move || {
            let h = Hostile::attach(&env, Options::default(), Duration::from_secs(30))
                .map_err(|e| e.to_string())?;
            tx.send(()).unwrap();
            h.run(&stop).map_err(|e| e.to_string())
        });
        if rx.recv_timeout(MINUTE).is_err() {
            panic!("the hostile node did not attach: {:?}", t.join());
        }
        t
    });
    // One agent after the other, so that the world waits for joins long enough for the hostile
    // node to send forged JOINs for the slots that joined (it never claims a free one).
    let mut agents = Vec::new();
    for a in PAPER_TEAM {
        agents.extend(spawn_agents(m, &[a]));
        std::thread::sleep(Duration::from_millis(if attack { 250 } else { 0 }));
    }
    // From the last agent's start: the world starts the mission when it has joined.
    let start = Instant::now();
    let o = wait_with_watchdog(world, MINUTE);
    let took = start.elapsed();
    stop.store(true, Ordering::Relaxed);
    let stats = hostile.map(|t| t.join().expect("no panic").expect("the attack ran"));
    // Attacked, the mission is complete but says it refused messages (exit code 3).
    assert_eq!(
        o.status.code(),
        Some(if attack { 3 } else { 0 }),
        "world: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for a in agents {
        let o = wait_with_watchdog(a, MINUTE);
        assert!(
            o.status.success(),
            "agent: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    (
        std::fs::read_to_string(json).unwrap(),
        std::fs::read_to_string(dig).unwrap(),
        stats,
        took,
    )
}

#[test]
fn hostile_traffic_changes_nothing_for_honest_agents() {
    let reference = Mission::new("hostile-in");
    let (jin, din) = inproc(&reference);
    reference.assert_clean();

    let honest = Mission::new("hostile-honest");
    let (jh, dh, _, t_honest) = processes(&honest, false);
    honest.assert_clean();
    assert_eq!(
        dh, din,
        "the honest multi-process mission differs from in-process"
    );
    assert_eq!(jh, jin);

    let attacked = Mission::new("hostile-attacked");
    let (ja, da, stats, t_attacked) = processes(&attacked, true);
    let stats = stats.expect("stats of the attack");
    attacked.assert_clean();
    for (t, (a, b)) in din.lines().zip(da.lines()).enumerate() {
        assert_eq!(a, b, "digests differ first at line {t} ({stats:?})");
    }
    assert_eq!(din.lines().count(), da.lines().count(), "tick counts");
    let ((vin, invalid_in, din_lines), (va, invalid_a, da_lines)) = (masked(&jin), masked(&ja));
    assert_eq!((invalid_in, din_lines.len()), (0, 0));
    assert!(
        vin == va,
        "the reports differ beyond invalid_messages and degraded"
    );
    assert!(invalid_a > 0, "the world counted nothing it refused");
    // One line says how many were refused and from whom: the hostile node, by its pid.
    assert_eq!(da_lines.len(), 1, "{da_lines:?}");
    let line = &da_lines[0];
    assert!(
        line.starts_with(&format!("{invalid_a} invalid messages were refused: ")),
        "{line}"
    );
    assert!(
        line.contains(&format!("(pid {})", std::process::id())),
        "the hostile node (this process) is named: {line}"
    );
    // Throughout the mission: from its first ticks to its last.
    assert!(
        stats.first_tick.is_some_and(|t| t <= 5) && stats.last_tick >= 140 && stats.ticks >= 10,
        "the attack did not run through the mission: {stats:?}"
    );

    for (what, n) in [
        ("forged", stats.forged),
        ("stale", stats.stale),
        ("malformed", stats.malformed),
        ("flood", stats.flood),
        ("joins", stats.joins),
        ("readiness", stats.readiness),
        ("requests", stats.requests),
        ("bells", stats.bells),
    ] {
        assert!(n > 0, "no {what} messages were sent: {stats:?}");
    }
    assert_eq!(
        stats.requests_answered, 0,
        "a gatherer believed a forged request"
    );
    eprintln!(
        "hostile: sent {} messages ({stats:?}); the world counted {invalid_a} invalid; \
         mission {:.2} s honest, {:.2} s attacked",
        stats.total(),
        t_honest.as_secs_f64(),
        t_attacked.as_secs_f64()
    );
}
