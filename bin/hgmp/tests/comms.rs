//! An imperfect network (SPEC section 12) through the real binary: the multi-process runtime
//! against the in-process engine, byte for byte, with latency, loss and range, and what the
//! report says of the messages.

mod support;

use support::{Mission, assert_equivalent, both};

#[test]
fn latency_one_matches_inproc() {
    let args = [
        "--set",
        "comms.latency_to_hunter=1",
        "--set",
        "comms.latency_to_gatherer=1",
    ];
    assert_equivalent("comms-l1", "config/paper.toml", &[0, 1, 2], &args);
}

#[test]
fn latency_three_matches_inproc() {
    let args = [
        "--set",
        "comms.latency_to_hunter=3",
        "--set",
        "comms.latency_to_gatherer=3",
    ];
    assert_equivalent("comms-l3", "config/paper.toml", &[0, 1, 2], &args);
}

#[test]
fn loss_matches_inproc() {
    let args = ["--set", "comms.loss=0.2"];
    assert_equivalent("comms-loss", "config/paper.toml", &[0, 1, 2], &args);
}

#[test]
fn range_matches_inproc() {
    let args = ["--set", "comms.range=20", "--set", "comms.board=in_range"];
    assert_equivalent("comms-range", "config/paper.toml", &[0, 1, 2], &args);
}

#[test]
fn everything_at_once_without_fused_phases_matches_inproc() {
    let args = [
        "--set",
        "comms.latency_to_hunter=2",
        "--set",
        "comms.loss=0.3",
        "--set",
        "comms.range=30",
        "--set",
        "runtime.fuse_phases=false",
    ];
    assert_equivalent("comms-all", "config/paper.toml", &[7], &args);
}

#[test]
fn the_report_counts_the_messages_and_balances() {
    let m = Mission::new("comms-report");
    let args = [
        "--config",
        "config/paper.toml",
        "--seed",
        "3",
        "--set",
        "comms.latency_to_hunter=2",
        "--set",
        "comms.latency_to_gatherer=1",
        "--set",
        "comms.loss=0.2",
        "--set",
        "comms.range=25",
    ];
    let r = report_of_both(&m, &args);
    let c = &r["mission"]["comms"];
    let total = &c["total"];
    assert!(n(total, "sent") > 100, "{c}");
    assert!(n(total, "lost") > 0 && n(total, "out_of_range") > 0 && n(total, "late") > 0);
    assert!(n(c, "timeouts") > 0);
    // Every message sent is delivered, late, lost, out of range or still on its way.
    for (kind, k) in c["by_kind"].as_object().unwrap() {
        let parts: u64 = ["delivered", "late", "lost", "out_of_range", "in_flight"]
            .iter()
            .map(|f| n(k, f))
            .sum();
        assert_eq!(n(k, "sent"), parts, "{kind}: {k}");
    }
    assert_eq!(r["tasks"]["lost"], 0);
    assert_eq!(r["tasks"]["duplicated"], 0);
    assert_eq!(r["mission"]["invalid_messages"], 0);
    m.assert_clean();
}

/// The report of `args` run in-process and as processes (the two the same).
fn report_of_both(m: &Mission, args: &[&str]) -> serde_json::Value {
    let ((json, _), (ipc, _)) = both(m, args, std::time::Duration::from_secs(60));
    assert_eq!(json, ipc);
    serde_json::from_str(&json).unwrap()
}

/// The count `k` of `v`.
fn n(v: &serde_json::Value, k: &str) -> u64 {
    v[k].as_u64().unwrap_or_else(|| panic!("{k}: {v}"))
}

#[test]
fn a_perfect_network_counts_every_message_delivered() {
    let m = Mission::new("comms-none");
    let args = [
        "--config",
        "config/paper.toml",
        "--set",
        "mission.iterations=100",
    ];
    let r = report_of_both(&m, &args);
    let c = &r["mission"]["comms"];
    let total = &c["total"];
    assert!(n(total, "sent") > 0, "{c}");
    assert_eq!(n(total, "sent"), n(total, "delivered"), "{c}");
    for k in ["late", "lost", "out_of_range", "in_flight"] {
        assert_eq!(n(total, k), 0, "{k}: {c}");
    }
    assert_eq!((n(c, "timeouts"), n(c, "voided")), (0, 0), "{c}");
    m.assert_clean();
}

#[test]
fn the_summary_says_what_became_of_the_messages() {
    let m = Mission::new("comms-summary");
    let mut c = m.hgmp();
    c.args([
        "run",
        "--transport",
        "inproc",
        "--config",
        "config/reference.toml",
    ])
    .args(["--set", "mission.iterations=200", "--set", "comms.loss=0.1"]);
    let o = support::watchdog(c, std::time::Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for row in [
        "messages sent / delivered / late",
        "messages lost / out of range / in flight",
        "timeouts / agreements voided",
    ] {
        assert!(out.contains(row), "{row}: {out}");
    }
    m.assert_clean();
}
