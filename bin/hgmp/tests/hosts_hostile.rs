//! Forged traffic on the Zenoh side (issue 13): a mission across two hosts (support::netns)
//! while a hostile Zenoh client on the remote host (`hgmp_zenoh::hostile`: this test binary,
//! run again inside that namespace) puts and queries on the mission's keys with the wrong
//! sender, the wrong mission and malformed payloads for the whole mission. The mission must
//! end with the per-tick digests and the report of the same mission in-process (the count of
//! refused messages aside), and count what the world's host refused in
//! `mission.invalid_messages`, as on the iceoryx2 side (tests/hostile.rs).
//!
//! Needs root and `ip`/`unshare` (CI runs as root); otherwise it says loudly that it is
//! skipped.

mod support;

use std::time::Duration;
use support::Mission;
use support::netns::{Hosts, assert_ok, assert_rt_clean, bounded, inproc, output, skip};

const MINUTE: Duration = Duration::from_secs(60);
const CONFIG: &str = "config/paper.toml";
const SEED: u64 = 9;

/// A report without its count of refused messages and its `degraded` lines, that count and
/// those lines.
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

/// Not a test of its own: the hostile client, when the attack below runs this binary again in
/// the other namespace (with the mission and endpoint in its environment).
#[test]
#[ignore = "the hostile client of forged_zenoh_traffic_is_refused_counted_and_harmless"]
fn hostile_zenoh_client() {
    let (Ok(mission), Ok(connect)) = (
        std::env::var("HGMP_HOSTILE_MISSION"),
        std::env::var("HGMP_HOSTILE_CONNECT"),
    ) else {
        eprintln!("the hostile client runs only inside the attack test");
        return;
    };
    let opts = hgmp_zenoh::hostile::Options {
        mission,
        zenoh: hgmp_zenoh::ZenohOpts {
            connect: vec![connect],
            ..Default::default()
        },
        every: Duration::from_millis(40),
        at_most: Duration::from_secs(100),
    };
    let s = hgmp_zenoh::hostile::run(&opts).expect("the hostile client ran");
    println!(
        "HOSTILE rounds {} puts {} queries {}",
        s.rounds, s.puts, s.queries
    );
}

#[test]
fn forged_zenoh_traffic_is_refused_counted_and_harmless() {
    if skip("hosts-hostile") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-hostile");
    let (jin, din, _) = inproc(&m, CONFIG, SEED);
    let (json, dig, log) = (m.path("z.json"), m.path("z.dig"), m.path("z.log"));
    let endpoint = hosts.endpoint("tcp");
    let mut a = bounded(
        &format!(
            "world --mission {} --config {CONFIG} --seed {SEED} --listen {endpoint} \
             --remote gatherer:1,hunter:3 --json {} --digests {}",
            m.name,
            json.display(),
            dig.display()
        ),
        &log,
    );
    a.push_str(" &\nw=$!\n");
    for (r, i) in [("hunter", 0), ("hunter", 1), ("hunter", 2), ("gatherer", 0)] {
        a.push_str(&bounded(
            &format!("{r} --mission {} --id {i}", m.name),
            &log,
        ));
        a.push_str(" &\n");
    }
    a.push_str("wait $w; s=$?; wait; exit $s\n");
    let world = hosts.spawn_shm_checked(0, &m, "rt-a", &a);
    let exe = std::env::current_exe().expect("this test binary");
    let hostile = hosts.spawn(
        1,
        &m,
        "rt-h",
        &format!(
            "HGMP_HOSTILE_MISSION={} HGMP_HOSTILE_CONNECT={endpoint} timeout -s KILL 120 {} \
             hostile_zenoh_client --exact --include-ignored --nocapture --test-threads 1",
            m.name,
            exe.display()
        ),
    );
    let aways: Vec<_> = [("gatherer", 1), ("hunter", 3)]
        .iter()
        .enumerate()
        .map(|(k, (r, i))| {
            let b = bounded(
                &format!("{r} --mission {} --id {i} --connect {endpoint}", m.name),
                &log,
            );
            hosts.spawn_shm_checked(1, &m, &format!("rt-b{k}"), &b)
        })
        .collect();
    // Complete, but it refused messages: exit code 3, which the report's `degraded` explains.
    let o = support::wait_with_watchdog(world, 2 * MINUTE);
    assert_eq!(
        o.status.code(),
        Some(3),
        "world's host: {}\nlogs: {}",
        output(&o),
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    for o in aways {
        assert_ok(o, MINUTE, "remote host", &log);
    }
    let h = support::wait_with_watchdog(hostile, MINUTE);
    assert!(h.status.success(), "the hostile client: {}", output(&h));
    let said = String::from_utf8_lossy(&h.stdout);
    // With --nocapture the harness's `test NAME ... ` comes first on the line.
    let line = said
        .lines()
        .find_map(|l| l.find("HOSTILE ").map(|i| &l[i..]))
        .unwrap_or_else(|| panic!("the hostile client's stats: {said}"));
    let num = |word: &str| -> u64 {
        let w: Vec<&str> = line.split(' ').collect();
        let i = w.iter().position(|x| *x == word).expect(word);
        w[i + 1].parse().expect("a number")
    };
    let (puts, queries) = (num("puts"), num("queries"));
    let dz = std::fs::read_to_string(&dig).expect("the world's digests");
    let jz = std::fs::read_to_string(&json).expect("the world's report");
    for (t, (x, y)) in din.lines().zip(dz.lines()).enumerate() {
        assert_eq!(x, y, "digests differ first at line {t}");
    }
    assert_eq!(din.lines().count(), dz.lines().count(), "tick counts");
    let ((rin, iin, din_lines), (rz, iz, dz_lines)) = (masked(&jin), masked(&jz));
    assert!(
        rin == rz,
        "the reports differ beyond invalid_messages and degraded"
    );
    assert!(din_lines.is_empty(), "{din_lines:?}");
    assert_eq!(dz_lines.len(), 1, "{dz_lines:?}");
    assert!(
        dz_lines[0].starts_with(&format!("{} invalid messages were refused: ", iz - iin)),
        "{}",
        dz_lines[0]
    );
    eprintln!(
        "hostile zenoh client: {} rounds, {puts} puts, {queries} queries; invalid_messages \
         {iin} in-process, {iz} across hosts under attack",
        num("rounds")
    );
    assert!(puts > 1000, "the attack ran the whole mission: {line}");
    // Frames of another protocol version, every round on every slot's key: named once a slot.
    let logs = std::fs::read_to_string(&log).unwrap_or_default();
    let named = logs.matches("come from another build of hgmp").count();
    let slots = 6;
    assert!(
        (1..=slots + 1).contains(&named),
        "{named} warnings of another build, for {slots} slots"
    );
    // Every put on `up` reaches the world's host and is refused there (queries to gatherer 1
    // are refused on the other host, and those are not in this report).
    assert!(
        iz >= iin + puts / 2,
        "refusals counted: {iz} (in-process {iin}) for {puts} forged puts"
    );
    assert!(hosts.wait_empty(Duration::from_secs(10)));
    drop(hosts);
    m.assert_clean();
    assert_rt_clean(&m, &["rt-a", "rt-b0", "rt-b1", "rt-h"]);
}
