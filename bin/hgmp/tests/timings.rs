//! `--timings`: a timing report beside the byte-identical one, from a launched mission, from a
//! world started by hand, and in-process.

mod support;

use serde_json::Value;
use std::time::Duration;
use support::{Mission, PAPER_TEAM, both, spawn_agents, spawn_world, wait_with_watchdog, watchdog};

const MINUTE: Duration = Duration::from_secs(60);

fn names(v: &Value, section: &str) -> Vec<String> {
    v[section]
        .as_array()
        .unwrap_or_else(|| panic!("no {section}: {v}"))
        .iter()
        .map(|r| r["name"].as_str().unwrap().to_owned())
        .collect()
}

fn read(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn timings_measure_every_phase_and_message_and_leave_the_report_as_it_is() {
    let m = Mission::new("timings");
    let t = m.path("t.json");
    let ((jin, din), (jipc, dipc)) = both(
        &m,
        &["--seed", "3", "--timings", t.to_str().unwrap()],
        MINUTE,
    );
    assert!(jin == jipc, "the reports differ with --timings");
    assert_eq!(din, dipc, "the digests differ with --timings");
    // The last run (ipc) wrote the file.
    let v = read(&t);
    assert_eq!(v["timings_version"], 1);
    assert_eq!(v["ticks"], 1000);
    assert!(v["ticks_per_s"].as_f64().unwrap() > 0.0);
    for part in ["spawn_ms", "join_ms", "first_tick_ms", "total_ms"] {
        assert!(v["startup"][part].as_f64().unwrap() > 0.0, "{part}: {v}");
    }
    let phases = names(&v, "phases");
    // Fused phases (the default): observe carries announce, ready carries the step.
    for p in ["observe", "ready"] {
        assert!(phases.contains(&p.to_string()), "{p}: {phases:?}");
    }
    let messages = names(&v, "messages");
    for k in [
        "observation",
        "board",
        "phase_signal",
        "announcement",
        "step",
        "readiness",
        "offer",
        "reply",
        "round_trip",
    ] {
        assert!(messages.contains(&k.to_string()), "{k}: {messages:?}");
    }
    // Phases 4 and 5 woke only the agents a negotiation involved: fewer replies than every
    // hunter in phase 4 and every agent in phase 5 would give, and some.
    let count = |section: &str, name: &str| {
        v[section]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == name)
            .map_or(0, |r| r["count"].as_u64().unwrap())
    };
    let negotiations = count("phases", "negotiate");
    let phase4 = count("messages", "done") + count("messages", "negotiation_report");
    let phase5 = count("messages", "step") - 6 * 1000;
    assert!(negotiations > 0, "{v}");
    assert!(
        phase4 > 0 && phase4 < 4 * negotiations,
        "phase 4: {phase4} replies in {negotiations} negotiations"
    );
    assert!(
        phase5 > 0 && phase5 < 6 * negotiations,
        "phase 5: {phase5} steps in {negotiations} negotiations"
    );
    let slowest = names(&v, "slowest_agents");
    assert!(!slowest.is_empty() && slowest.len() <= 5, "{slowest:?}");
    assert!(
        slowest
            .iter()
            .all(|a| a.starts_with("hunter:") || a.starts_with("gatherer:"))
    );
    for row in v["messages"].as_array().unwrap() {
        let (p50, p99, max) = (
            row["p50_us"].as_f64().unwrap(),
            row["p99_us"].as_f64().unwrap(),
            row["max_us"].as_f64().unwrap(),
        );
        assert!(p50 <= p99 && p99 <= max * 1.001, "{row}");
    }
    m.assert_clean();
}

#[test]
fn a_world_started_by_hand_gathers_its_agents_timings() {
    let m = Mission::new("timings-hand");
    let t = m.path("w.json");
    let world = spawn_world(&m, &["--seed", "4", "--timings", t.to_str().unwrap()]);
    let agents = spawn_agents(&m, &PAPER_TEAM);
    let o = wait_with_watchdog(world, MINUTE);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for a in agents {
        assert!(wait_with_watchdog(a, MINUTE).status.success());
    }
    let v = read(&t);
    // No launcher: no spawn time; the join counts from the world's start.
    assert!(v["startup"]["spawn_ms"].is_null(), "{v}");
    assert!(v["startup"]["join_ms"].as_f64().unwrap() > 0.0);
    // What only agents measure came through their books.
    let messages = names(&v, "messages");
    for k in ["observation", "offer", "reply"] {
        assert!(messages.contains(&k.to_string()), "{k}: {messages:?}");
    }
    m.assert_clean();
}

#[test]
fn a_table_after_the_summary_and_in_process_only_the_ticks() {
    let m = Mission::new("timings-table");
    let mut c = m.hgmp();
    c.args(["run", "--mission", &m.name, "--seed", "2", "--timings", "-"]);
    let o = watchdog(c, MINUTE);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "timings: 1000 ticks",
        "phase (signal to last reply)",
        "offer",
        "slowest agents",
    ] {
        assert!(out.contains(want), "{want}: {out}");
    }
    let t = m.path("in.json");
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--timings"])
        .arg(&t);
    assert!(watchdog(c, MINUTE).status.success());
    let v = read(&t);
    assert_eq!(v["ticks"], 1000);
    assert_eq!(v["tick"]["count"], 999);
    assert!(v["phases"].as_array().unwrap().is_empty());
    m.assert_clean();
}
