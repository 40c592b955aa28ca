//! Faults across two hosts (issue 13; support::netns): a remote agent killed, a partition (the
//! link between the hosts down, then up), and the world's host gone. A remote agent that is
//! gone is seen through its Zenoh liveliness token and lost as a local one whose process
//! exited (the recovery window applies). A killed agent rejoins when started again (by hand
//! here, as its host's supervisor would); agents cut off by a partition wait for the link
//! (`--rejoin-for`) and rejoin on their own when it comes back, or leave once that wait is
//! over; agents whose world's host is gone leave at once. No task is lost or counted twice,
//! and nothing is left behind (each host's private /dev/shm is checked empty at its end).
//!
//! Needs root and `ip`/`unshare` (CI runs as root); otherwise each test says loudly that it is
//! skipped.

mod support;

use serde_json::Value;
use std::process::Child;
use std::time::{Duration, Instant};
use support::netns::{Hosts, assert_rt_clean, bounded, output, skip};
use support::{Mission, wait_with_watchdog};

const MINUTE: Duration = Duration::from_secs(60);
/// The paper's team.
const TEAM: [(&str, u32); 6] = [
    ("hunter", 0),
    ("hunter", 1),
    ("hunter", 2),
    ("hunter", 3),
    ("gatherer", 0),
    ("gatherer", 1),
];

/// The world (progress lines to `progress`; `extra`: more of its options) and the agents not
/// in `remote` (`gatherer:1,...`, then more options of the world) in namespace 0, by hand.
fn start_home(hosts: &Hosts, m: &Mission, extra: &str, remote: &str) -> Child {
    let names = remote.split(' ').next().unwrap_or_default();
    let log = m.path("home.log");
    let mut a = format!(
        "RUST_LOG=info {} &\nw=$!\n",
        bounded(
            &format!(
                "world --mission {} --config config/paper.toml --seed 4 {} --progress \
                 --listen {} --remote {remote} --json {} {extra}",
                m.name,
                if extra.contains("--pace-ms") {
                    ""
                } else {
                    "--pace-ms 10"
                },
                hosts.endpoint("tcp"),
                m.path("report.json").display(),
            ),
            &log
        )
        .replace(">/dev/null", &format!(">{}", m.path("progress").display()))
    );
    for (r, i) in TEAM {
        if names.split(',').any(|n| n == format!("{r}:{i}")) {
            continue;
        }
        let line = bounded(&format!("{r} --mission {} --id {i}", m.name), &log);
        a.push_str(&format!("{line} &\n"));
    }
    a.push_str("wait $w; s=$?; wait; exit $s\n");
    hosts.spawn_shm_checked(0, m, "rt-a", &a)
}

/// Agent `who` (`gatherer 1`) in namespace 1, runtime folder `rt`; its pid written to
/// `<rt>.pid` (not under `timeout`: the test kills it by that pid).
fn start_away(hosts: &Hosts, m: &Mission, who: &str, rt: &str, extra: &str) -> Child {
    let (role, id) = who.split_once(' ').expect("role index");
    let log = m.path(&format!("{rt}.log"));
    let b = format!(
        "RUST_LOG=info \"$HGMP\" {role} --mission {} --id {id} --connect {} {extra} 2>>{} >/dev/null &\n\
         echo $! > {}\nwait $!\n",
        m.name,
        hosts.endpoint("tcp"),
        log.display(),
        m.path(&format!("{rt}.pid")).display(),
    );
    hosts.spawn_shm_checked(1, m, rt, &b)
}

/// The last tick the world said it finished.
fn tick(m: &Mission) -> u32 {
    let text = std::fs::read_to_string(m.path("progress")).unwrap_or_default();
    text.lines()
        .rev()
        .find_map(|l| l.strip_prefix("progress ")?.split(' ').next()?.parse().ok())
        .unwrap_or(0)
}

/// Wait (bounded) until the world is past tick `t`.
fn wait_tick(m: &Mission, t: u32, timeout: Duration) {
    let end = Instant::now() + timeout;
    while tick(m) < t {
        assert!(
            Instant::now() < end,
            "the world did not reach tick {t} (at {}); logs: {}",
            tick(m),
            std::fs::read_to_string(m.path("home.log")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Wait (bounded) until the world's host has lost `agent` (`gatherer:1`), as its log says:
/// a process started again before that would join a slot whose old session the world's host
/// still counts as live (a remote host's restart must come after the loss is seen).
fn wait_lost(m: &Mission, agent: &str) {
    let end = Instant::now() + MINUTE;
    loop {
        let log = std::fs::read_to_string(m.path("home.log")).unwrap_or_default();
        if log
            .lines()
            .any(|l| l.contains("the mission goes on without it") && l.contains(agent))
        {
            return;
        }
        assert!(Instant::now() < end, "{agent} was never lost; logs: {log}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Wait (bounded) for a process started by `start_away` to write its pid.
fn pid_of(m: &Mission, rt: &str) -> String {
    let path = m.path(&format!("{rt}.pid"));
    let end = Instant::now() + MINUTE;
    loop {
        if let Ok(p) = std::fs::read_to_string(&path)
            && !p.trim().is_empty()
        {
            return p.trim().to_string();
        }
        assert!(Instant::now() < end, "no pid in {}", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn kill9(pid: &str) {
    let _ = std::process::Command::new("kill")
        .args(["-9", pid])
        .status();
}

/// The world's report, after its host's processes ended (exit 0, or 3: degraded, as a mission
/// with lost agents is).
fn report(home: Child, m: &Mission) -> Value {
    let o = wait_with_watchdog(home, 2 * MINUTE);
    let logs = std::fs::read_to_string(m.path("home.log")).unwrap_or_default();
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "world's host: {}\nlogs: {logs}",
        output(&o)
    );
    let text = std::fs::read_to_string(m.path("report.json")).expect("the world's report");
    serde_json::from_str(&text).expect("a JSON report")
}

/// The report's line of agent `name` (`gatherer:1`).
fn agent<'a>(r: &'a Value, name: &str) -> &'a Value {
    let (role, id) = name.split_once(':').unwrap();
    let id: u64 = id.parse().unwrap();
    r["agents"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| {
            a["role"]
                .as_str()
                .is_some_and(|x| x.eq_ignore_ascii_case(role))
                && a["id"] == id
        })
        .unwrap_or_else(|| panic!("{name} in {}", r["agents"]))
}

/// `agents` were lost and came back; no task lost or counted twice.
fn assert_lost_and_back(r: &Value, agents: &[&str]) {
    assert_eq!(r["tasks"]["lost"], 0, "{}", r["tasks"]);
    assert_eq!(r["tasks"]["duplicated"], 0, "{}", r["tasks"]);
    assert_eq!(r["complete"], true, "the report is complete");
    for name in agents {
        let a = agent(r, name);
        assert!(a["lost_at"].is_u64(), "{name} was lost: {a}");
        assert!(a["rejoined_at"].is_u64(), "{name} came back: {a}");
        assert_eq!(a["alive"], true, "{a}");
    }
}

fn assert_clean(hosts: Hosts, m: &Mission, rts: &[&str]) {
    assert!(
        hosts.wait_empty(Duration::from_secs(10)),
        "processes left in the namespaces"
    );
    drop(hosts);
    m.assert_clean();
    assert_rt_clean(m, rts);
}

/// A killed remote agent is seen through its token at once, as a local one whose process
/// exited, not given up on after three phase deadlines (5 s each here). Said by the report's
/// detection, not by a count of ticks, which a loaded machine stretches or squeezes.
fn assert_seen_through_its_token(r: &Value, name: &str) {
    let dets = r["faults"]["detections"].as_array().expect("detections");
    let d = dets
        .iter()
        .find(|d| d["agent"] == name)
        .unwrap_or_else(|| panic!("{name} in {dets:?}"));
    // Its proxy on the world's host leaves with the token ("exited"), or is found dead.
    assert!(
        matches!(d["how"].as_str(), Some("exited" | "dead-node")),
        "how {name} was seen gone: {d}"
    );
}

#[test]
fn a_remote_agent_killed_is_lost_at_once_and_rejoins_by_hand() {
    if skip("hosts-kill") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-kill");
    let home = start_home(&hosts, &m, "", "gatherer:1");
    let first = start_away(&hosts, &m, "gatherer 1", "rt-b", "");
    wait_tick(&m, 150, MINUTE);
    let killed_at = tick(&m);
    kill9(&pid_of(&m, "rt-b"));
    let _ = wait_with_watchdog(first, MINUTE);
    std::fs::remove_file(m.path("rt-b.pid")).unwrap();
    // Started again by hand on its host, in the same runtime folder (the dead one's files in
    // it), once the world's host has lost it: it joins the running mission.
    wait_lost(&m, "gatherer:1");
    let again = start_away(&hosts, &m, "gatherer 1", "rt-b", "");
    let r = report(home, &m);
    let o = wait_with_watchdog(again, MINUTE);
    assert!(o.status.success(), "restarted gatherer: {}", output(&o));
    assert_lost_and_back(&r, &["gatherer:1"]);
    let g = agent(&r, "gatherer:1");
    let lost_at = g["lost_at"].as_u64().unwrap();
    eprintln!(
        "killed after tick {killed_at}, lost in tick {lost_at}, back in tick {}",
        g["rejoined_at"]
    );
    assert_seen_through_its_token(&r, "gatherer:1");
    assert_clean(hosts, &m, &["rt-a", "rt-b"]);
}

/// A Zenoh config with a short lease: a partition is seen within about a second.
fn short_lease(m: &Mission) -> String {
    let path = m.path("zenoh.json5");
    std::fs::write(
        &path,
        "{ transport: { link: { tx: { lease: 1000, keep_alive: 4 } } } }\n",
    )
    .unwrap();
    format!("--zenoh-config {}", path.display())
}

#[test]
fn a_partition_loses_the_remote_agents_and_they_rejoin_on_their_own_after_it() {
    if skip("hosts-partition") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-partition");
    let z = short_lease(&m);
    // 20 ms a tick: the mission outlasts the partition and the reconnection (Zenoh retries
    // every 1 to 4 s).
    let extra = "--pace-ms 20 --set runtime.phase_deadline_ms=300";
    let home = start_home(&hosts, &m, extra, &format!("gatherer:1,hunter:3 {z}"));
    let mut aways = [
        start_away(&hosts, &m, "gatherer 1", "rt-b0", &z),
        start_away(&hosts, &m, "hunter 3", "rt-b1", &z),
    ];
    wait_tick(&m, 100, MINUTE);
    hosts.link(1, false).expect("link down");
    let cut_at = tick(&m);
    // Past both ends' leases (1 s): the world lost them, they lost the world's token.
    std::thread::sleep(Duration::from_secs(3));
    let at = tick(&m);
    std::thread::sleep(Duration::from_millis(600));
    assert!(tick(&m) > at, "the mission goes on without them");
    for a in &mut aways {
        assert!(
            a.try_wait().expect("try_wait").is_none(),
            "a remote agent cut off waits for the link (--rejoin-for); logs: {}",
            std::fs::read_to_string(m.path("rt-b0.log")).unwrap_or_default()
        );
    }
    hosts.link(1, true).expect("link up");
    let up_at = tick(&m);
    let r = report(home, &m);
    for (a, rt) in aways.into_iter().zip(["rt-b0", "rt-b1"]) {
        let o = wait_with_watchdog(a, MINUTE);
        assert!(
            o.status.success(),
            "a remote agent that rejoined on its own: {}\nlogs: {}",
            output(&o),
            std::fs::read_to_string(m.path(&format!("{rt}.log"))).unwrap_or_default()
        );
    }
    assert_lost_and_back(&r, &["gatherer:1", "hunter:3"]);
    for name in ["gatherer:1", "hunter:3"] {
        let a = agent(&r, name);
        let (lost, back) = (
            a["lost_at"].as_u64().unwrap(),
            a["rejoined_at"].as_u64().unwrap(),
        );
        eprintln!(
            "partition: {name} cut off after tick {cut_at}, lost in tick {lost}, link up after \
             tick {up_at}, back in tick {back} (not restarted)"
        );
        assert!(lost + 10 >= u64::from(cut_at), "{name} lost in tick {lost}");
        assert!(back + 10 >= u64::from(up_at), "{name} back in tick {back}");
    }
    assert_clean(hosts, &m, &["rt-a", "rt-b0", "rt-b1"]);
}

#[test]
fn a_partition_longer_than_rejoin_for_makes_the_remote_agents_leave() {
    if skip("hosts-partition-long") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-partition-long");
    let z = short_lease(&m);
    let deadline = "--set runtime.phase_deadline_ms=300";
    let home = start_home(&hosts, &m, deadline, &format!("gatherer:1,hunter:3 {z}"));
    let wait = format!("{z} --rejoin-for 1.5");
    let firsts = [
        start_away(&hosts, &m, "gatherer 1", "rt-b0", &wait),
        start_away(&hosts, &m, "hunter 3", "rt-b1", &wait),
    ];
    wait_tick(&m, 120, MINUTE);
    hosts.link(1, false).expect("link down");
    let down = Instant::now();
    // Cut off from the world's host (its token went with the lease) for longer than
    // --rejoin-for, the remote agents leave on their own, in bounded time.
    for f in firsts {
        let o = wait_with_watchdog(f, MINUTE);
        assert!(!o.status.success(), "a remote agent cut off says it failed");
    }
    let gone = down.elapsed();
    let at = tick(&m);
    std::thread::sleep(Duration::from_millis(500));
    assert!(tick(&m) > at, "the mission goes on without them");
    hosts.link(1, true).expect("link up");
    for rt in ["rt-b0", "rt-b1"] {
        std::fs::remove_file(m.path(&format!("{rt}.pid"))).unwrap();
    }
    // Started again by hand (as their host's supervisor would): they rejoin.
    let agains = [
        start_away(&hosts, &m, "gatherer 1", "rt-b0", &z),
        start_away(&hosts, &m, "hunter 3", "rt-b1", &z),
    ];
    let r = report(home, &m);
    for a in agains {
        let o = wait_with_watchdog(a, MINUTE);
        assert!(o.status.success(), "a rejoined agent: {}", output(&o));
    }
    eprintln!(
        "partition: the remote agents left {:.2} s after the link went down (lease 1 s, \
         --rejoin-for 1.5 s)",
        gone.as_secs_f64()
    );
    // They waited out --rejoin-for; that they left at all, the watchdogs above showed.
    assert!(gone >= Duration::from_millis(1500), "{gone:?}");
    assert_lost_and_back(&r, &["gatherer:1", "hunter:3"]);
    assert_clean(hosts, &m, &["rt-a", "rt-b0", "rt-b1"]);
}

#[test]
fn remote_agents_leave_when_the_worlds_host_goes_away() {
    if skip("hosts-world-gone") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-world-gone");
    let home = start_home(&hosts, &m, "", "gatherer:1,hunter:3");
    // A --rejoin-for of ten minutes: agents that waited it out would outlast the watchdog.
    let rejoin = "--rejoin-for 600";
    let aways = [
        start_away(&hosts, &m, "gatherer 1", "rt-b0", rejoin),
        start_away(&hosts, &m, "hunter 3", "rt-b1", rejoin),
    ];
    wait_tick(&m, 50, MINUTE);
    // Every process of the world's host killed at once, as a host that crashes.
    let start = Instant::now();
    let mut pids = Vec::new();
    for line in std::process::Command::new("ip")
        .args(["netns", "pids", &hosts.names[0]])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default()
        .lines()
    {
        pids.push(line.trim().to_string());
    }
    let _ = std::process::Command::new("kill")
        .arg("-9")
        .args(&pids)
        .status();
    let _ = wait_with_watchdog(home, MINUTE);
    for a in aways {
        let o = wait_with_watchdog(a, MINUTE);
        assert!(
            !o.status.success(),
            "a remote agent whose world is gone fails"
        );
    }
    // The host refuses the connection: they left at once (the watchdog of a minute above),
    // not after --rejoin-for.
    let secs = start.elapsed().as_secs_f64();
    eprintln!("the remote agents left {secs:.2} s after the world's host went away");
    // Only the remote host's folders: the killed host's are left as a crash leaves them.
    assert!(hosts.wait_empty(Duration::from_secs(10)));
    assert_rt_clean(&m, &["rt-b0", "rt-b1"]);
}

#[test]
fn an_agent_killed_under_a_shared_bridge_is_lost_at_once() {
    if skip("hosts-bridge-kill") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-bridge-kill");
    let home = start_home(&hosts, &m, "", "gatherer:1,hunter:3");
    let log = m.path("rt-b0.log");
    // One bridge for both remote agents, which run as on one host; the bridge lives on.
    let b = format!(
        "\"$HGMP\" bridge --mission {name} --local gatherer:1,hunter:3 --connect {} 2>>{log} &\n\
         b=$!\n\
         \"$HGMP\" gatherer --mission {name} --id 1 2>>{log} >/dev/null &\n\
         echo $! > {}\n\
         {} &\n\
         wait $b; s=$?; wait; exit $s\n",
        hosts.endpoint("tcp"),
        m.path("rt-b0.pid").display(),
        bounded(
            &format!("hunter --mission {} --id 3", m.name),
            &m.path("rt-b0.log")
        ),
        name = m.name,
        log = log.display(),
    );
    let away = hosts.spawn(1, &m, "rt-b0", &b);
    wait_tick(&m, 150, MINUTE);
    let killed_at = tick(&m);
    kill9(&pid_of(&m, "rt-b0"));
    let r = report(home, &m);
    let o = wait_with_watchdog(away, MINUTE);
    assert!(o.status.success(), "the shared bridge: {}", output(&o));
    assert_eq!(r["tasks"]["lost"], 0, "{}", r["tasks"]);
    assert_eq!(r["tasks"]["duplicated"], 0, "{}", r["tasks"]);
    let g = agent(&r, "gatherer:1");
    let lost_at = g["lost_at"].as_u64().expect("gatherer:1 was lost");
    eprintln!("killed after tick {killed_at}, lost in tick {lost_at} (its bridge lives on)");
    // Its token went with its node (looked at every 100 ms).
    assert_seen_through_its_token(&r, "gatherer:1");
    assert!(
        agent(&r, "hunter:3")["lost_at"].is_null(),
        "hunter:3 lives on"
    );
    assert_clean(hosts, &m, &["rt-a", "rt-b0"]);
}

/// CBBA with a gatherer on each host, their consensus slices through the bridges: the remote
/// one SIGKILLed mid-mission and started again by hand. The world's recording verifies, every
/// tick and the report (the loss, where in its tick it came, the rejoin), and its events as a
/// planned case give the same mission in-process, tick for tick.
#[test]
fn cbba_with_a_remote_gatherer_killed_and_restarted_replays_exactly() {
    if skip("hosts-cbba-kill") {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-cbba-kill");
    let (rec, dig) = (m.path("w.hgr"), m.path("w.digests"));
    let extra = format!(
        "--set allocator=cbba --record {} --digests {}",
        rec.display(),
        dig.display()
    );
    let home = start_home(&hosts, &m, &extra, "gatherer:1");
    let first = start_away(&hosts, &m, "gatherer 1", "rt-b", "");
    wait_tick(&m, 150, MINUTE);
    kill9(&pid_of(&m, "rt-b"));
    let _ = wait_with_watchdog(first, MINUTE);
    std::fs::remove_file(m.path("rt-b.pid")).unwrap();
    wait_lost(&m, "gatherer:1");
    let again = start_away(&hosts, &m, "gatherer 1", "rt-b", "");
    let r = report(home, &m);
    let o = wait_with_watchdog(again, MINUTE);
    assert!(o.status.success(), "restarted gatherer: {}", output(&o));
    assert_eq!(r["config"]["allocator"], "cbba");
    assert_lost_and_back(&r, &["gatherer:1"]);
    assert_seen_through_its_token(&r, "gatherer:1");
    // Every tick and the report are the re-simulation's: also the peer slices that the dead
    // gatherer's successor must not count (sent to its predecessor, held by a bridge).
    let mut c = m.hgmp();
    c.args(["replay", "--verify"]).arg(&rec);
    let v = support::watchdog(c, 2 * MINUTE);
    let out = String::from_utf8_lossy(&v.stdout);
    assert!(
        v.status.success() && out.contains("ticks match the re-simulation, and so does the report"),
        "{out}{}",
        String::from_utf8_lossy(&v.stderr)
    );
    let (faults, d2) = (m.path("f.toml"), m.path("f.digests"));
    let mut c = m.hgmp();
    c.arg("replay").arg(&rec).arg("--faults-out").arg(&faults);
    assert!(support::watchdog(c, MINUTE).status.success());
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--config"])
        .arg(&faults)
        .arg("--digests")
        .arg(&d2);
    let o = support::watchdog(c, MINUTE);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan = std::fs::read_to_string(&faults).unwrap();
    if plan.contains(hgmp_record::faults_out::NOT_EXACT) {
        eprintln!("the kill came mid-negotiation: its planned case is not exact (said in it)");
    } else {
        assert_eq!(
            std::fs::read_to_string(&dig).unwrap(),
            std::fs::read_to_string(&d2).unwrap(),
            "the planned case is the mission whose remote gatherer was killed"
        );
    }
    assert_clean(hosts, &m, &["rt-a", "rt-b"]);
}
