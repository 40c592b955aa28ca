//! The versions handshake end to end, in one process over the loopback, with no shared memory:
//! a stand-in world's host (a Zenoh peer answering the mission's key as a bridge of another
//! build would) is refused by a host of agents' bridge and by a watcher at once, long before
//! their join timeout, with an error naming both sides' versions and what to do; the same
//! build's reply passes.

use hgmp_shm::MissionFile;
use hgmp_zenoh::watch::RemoteWatch;
use hgmp_zenoh::{BridgeArgs, BridgeError, Mismatch, Side, USE_ONE_BUILD, Versions, ZenohOpts};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Far beyond any answer on the loopback: a refusal must come long before it.
const JOIN_TIMEOUT: Duration = Duration::from_secs(60);

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn file(mission: &str) -> MissionFile {
    MissionFile {
        name: mission.into(),
        config_text: String::new(),
        base_dir: ".".into(),
        overrides: vec![],
        world_pid: 1,
        world_start: 2,
        timings: false,
    }
}

/// A world's host that answers `hgmp/<mission>/mission` with `reply`, listening on the
/// loopback; its endpoint.
fn world_host(mission: &str, reply: String) -> (zenoh::Session, impl Sized, String) {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"peer\"").unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c.insert_json5("listen/endpoints", &format!("[\"{endpoint}\"]"))
        .unwrap();
    let session = zenoh::open(c).wait().unwrap();
    let key = format!("hgmp/{mission}/mission");
    let answer = key.clone();
    let queryable = session
        .declare_queryable(key)
        .callback(move |q| {
            let _ = q.reply(&answer, reply.clone()).wait();
        })
        .wait()
        .unwrap();
    (session, queryable, endpoint)
}

fn connect(endpoint: &str) -> ZenohOpts {
    ZenohOpts {
        connect: vec![endpoint.into()],
        ..Default::default()
    }
}

/// What a host of agents' bridge says of a world's host that answers with `reply`, and when.
fn agents_bridge(mission: &str, reply: String) -> (BridgeError, Duration) {
    let (_host, _q, endpoint) = world_host(mission, reply);
    let start = Instant::now();
    let r = hgmp_zenoh::spawn(BridgeArgs {
        mission: mission.into(),
        side: Side::Remote {
            local: vec![hgmp_model::messages::AgentId::hunter(0)],
        },
        zenoh: connect(&endpoint),
        join_timeout: JOIN_TIMEOUT,
        rejoin_for: Duration::ZERO,
    });
    let e = r.err().expect("the bridge refuses the world's host");
    (e, start.elapsed())
}

fn assert_names_both_sides(e: &BridgeError, there: &str) {
    let text = e.to_string();
    assert!(text.contains(&Versions::here().to_string()), "{text}");
    assert!(text.contains(there), "{text}");
    assert!(text.contains(USE_ONE_BUILD), "{text}");
}

#[test]
fn an_older_world_host_without_versions_is_refused_at_once() {
    let old = serde_json::to_string(&file("hs-old")).unwrap();
    let (e, took) = agents_bridge("hs-old", old);
    assert!(
        matches!(e, BridgeError::Versions(Mismatch::Missing { .. })),
        "{e}"
    );
    assert_names_both_sides(&e, "older build");
    assert!(took < JOIN_TIMEOUT / 2, "refused after {took:?}");
}

/// The mission file's reply with these versions (the handshake's fields, as the wire has them).
fn reply_of(mission: &str, v: &Versions) -> String {
    let json = serde_json::to_string(&file(mission)).unwrap();
    format!(
        "{},\"protocol_version\":{},\"frame_version\":{},\"bridge_version\":\"{}\"}}",
        json.strip_suffix('}').unwrap(),
        v.protocol_version,
        v.frame_version,
        v.bridge_version
    )
}

#[test]
fn a_world_host_of_other_versions_is_refused_at_once_by_a_bridge_and_a_watcher() {
    let mut other = Versions::here();
    other.frame_version += 1;
    let (e, took) = agents_bridge("hs-new", reply_of("hs-new", &other));
    assert!(
        matches!(e, BridgeError::Versions(Mismatch::Differ { .. })),
        "{e}"
    );
    assert_names_both_sides(&e, &other.to_string());
    assert!(took < JOIN_TIMEOUT / 2, "refused after {took:?}");

    let mut other = Versions::here();
    other.protocol_version -= 1;
    let (_host, _q, endpoint) = world_host("hs-watch", reply_of("hs-watch", &other));
    let start = Instant::now();
    let e = RemoteWatch::open("hs-watch", &connect(&endpoint), JOIN_TIMEOUT)
        .err()
        .expect("the watcher refuses the world's host");
    assert!(matches!(e, BridgeError::Versions(_)), "{e}");
    assert_names_both_sides(&e, &other.to_string());
    assert!(start.elapsed() < JOIN_TIMEOUT / 2);
}

#[test]
fn the_same_builds_reply_passes() {
    let (_host, _q, endpoint) = world_host("hs-same", reply_of("hs-same", &Versions::here()));
    let (got, _watch) = RemoteWatch::open("hs-same", &connect(&endpoint), JOIN_TIMEOUT)
        .unwrap_or_else(|e| panic!("the same build's reply: {e}"));
    assert_eq!(got, file("hs-same"));
}
