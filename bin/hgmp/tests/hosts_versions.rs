//! Two builds across hosts: a world's host older than the versions handshake
//! (`hgmp_zenoh::older`, a Zenoh peer on the loopback that answers as such a build does) and
//! this build's `hgmp hunter --connect` and `hgmp watch --connect`. Each stops at once, long
//! before its join timeout, with exit code 2 and the bridge's message naming both sides'
//! versions and what to do. No root, no network namespace, no shared memory.

mod support;

use hgmp_zenoh::older::OlderWorldHost;
use hgmp_zenoh::{USE_ONE_BUILD, Versions};
use std::time::{Duration, Instant};
use support::Mission;

/// Far beyond any answer on the loopback: the refusal must come long before it.
const JOIN_TIMEOUT_MS: &str = "60000";

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn older_world_host(m: &Mission) -> (OlderWorldHost, String) {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let file = hgmp_shm::MissionFile {
        name: m.name.clone(),
        config_text: std::fs::read_to_string(support::repo().join("config/paper.toml")).unwrap(),
        base_dir: support::repo(),
        overrides: vec![],
        world_pid: 1,
        world_start: 1,
        timings: false,
    };
    let host = OlderWorldHost::start(&file, &endpoint).expect("the older world's host listens");
    (host, endpoint)
}

fn assert_refused(o: &std::process::Output, took: Duration, what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{what}: {o:?}");
    for word in ["older build", USE_ONE_BUILD, &Versions::here().to_string()] {
        assert!(err.contains(word), "{what} says {word:?}: {err}");
    }
    assert!(
        took < Duration::from_secs(30),
        "{what} refused after {took:?}"
    );
    eprintln!("{what}: exit 2 after {took:?}: {}", err.trim());
}

#[test]
fn an_agent_and_a_watcher_of_another_build_than_the_worlds_host_stop_at_once_saying_why() {
    support::netns::need_bridge("hosts-versions");
    let m = Mission::new("hosts-versions");
    let (_host, endpoint) = older_world_host(&m);
    let start = Instant::now();
    let mut agent = m.hgmp();
    agent.args([
        "hunter",
        "--mission",
        &m.name,
        "--id",
        "0",
        "--connect",
        &endpoint,
    ]);
    agent.args(["--join-timeout-ms", JOIN_TIMEOUT_MS]);
    let o = support::watchdog(agent, Duration::from_secs(120));
    assert_refused(&o, start.elapsed(), "hgmp hunter --connect");

    let start = Instant::now();
    let mut watch = m.hgmp();
    watch.args(["watch", "--mission", &m.name, "--connect", &endpoint]);
    watch.args(["--headless", "140x40"]);
    let o = support::watchdog(watch, Duration::from_secs(120));
    assert_refused(&o, start.elapsed(), "hgmp watch --connect");
    m.assert_clean();
}
