//! Agents on two hosts (issue 13): the world and some agents in one network namespace, the
//! others in another (support::netns: a veth pair between them, a private /dev/shm per
//! process side), talking over Zenoh TCP; the report and the per-tick digests must be the bytes
//! of the in-process run of the same config and seed. Three seeds of two configs; one seed of
//! each is started by `hgmp run --listen --remote` (the launcher starts only the local agents),
//! the others by `hgmp world` and the agents by hand; one seed's remote agents share one
//! `hgmp bridge` (and one /dev/shm) on their host. One seed is also watched from the remote
//! host (`hgmp watch --connect`, headless), read-only over Zenoh. CBBA's gatherers, which talk
//! among themselves, on both hosts: their messages cross between the bridges (each remote
//! gatherer on a host of its own, so the world's host relays between them; or both behind one
//! bridge), on a perfect network and on one with latency and loss.
//!
//! Needs root and `ip`/`unshare` (CI runs as root); otherwise each test says loudly that it is
//! skipped. Every namespace and link it makes is removed by a guard, on every path.

mod support;

use std::process::Child;
use std::time::{Duration, Instant};
use support::Mission;
use support::netns::{Hosts, assert_ok, assert_rt_clean, bounded, inproc, skip};

const MINUTE: Duration = Duration::from_secs(60);

/// How the world's host starts.
#[derive(Clone, Copy, PartialEq)]
enum Start {
    /// `hgmp world --listen --remote` and each local agent by hand.
    ByHand,
    /// `hgmp run --listen --remote`: the launcher starts the world and the local agents.
    Run,
    /// As `ByHand`, and on the other host one `hgmp bridge` for its agents, which are
    /// started as on one host (without --connect), all in one /dev/shm.
    Bridge,
}

/// The mission with `config` and `seed` across two hosts: world and `home` agents in the
/// first namespace, each of `away` in the second (each its own process, with its own bridge
/// and /dev/shm). Returns (report, digests, seconds).
fn across(
    hosts: &Hosts,
    m: &Mission,
    (config, seed, start, watch): (&str, u64, Start, bool),
    home: &[(&str, u32)],
    away: &[(&str, u32)],
) -> (String, String, f64) {
    let (json, dig) = (
        m.path(&format!("{seed}.json")),
        m.path(&format!("{seed}.dig")),
    );
    let log = m.path(&format!("{seed}.log"));
    let endpoint = hosts.endpoint("tcp");
    let remote: Vec<String> = away.iter().map(|(r, i)| format!("{r}:{i}")).collect();
    let common = format!(
        "--mission {} --config {config} --seed {seed} --listen {endpoint} --remote {} --json {} --digests {}",
        m.name,
        remote.join(","),
        json.display(),
        dig.display()
    );
    let a = match start {
        Start::Run => format!("{}\n", bounded(&format!("run -q {common}"), &log)),
        Start::ByHand | Start::Bridge => {
            let mut a = bounded(&format!("world {common}"), &log);
            a.push_str(" &\nw=$!\n");
            for (r, i) in home {
                a.push_str(&bounded(
                    &format!("{r} --mission {} --id {i}", m.name),
                    &log,
                ));
                a.push_str(" &\n");
            }
            a.push_str("wait $w; s=$?; wait; exit $s\n");
            a
        }
    };
    let t0 = Instant::now();
    let world = hosts.spawn_shm_checked(0, m, "rt-a", &a);
    let screen = m.path(&format!("{seed}.watch"));
    let watcher = watch.then(|| {
        let w = bounded(
            &format!(
                "watch --mission {} --connect {endpoint} --headless 100x30 --out {}",
                m.name,
                screen.display()
            ),
            &log,
        );
        hosts.spawn_shm_checked(1, m, "rt-w", &w)
    });
    let others: Vec<Child> = if start == Start::Bridge {
        let mut b = bounded(
            &format!(
                "bridge --mission {} --local {} --connect {endpoint}",
                m.name,
                remote.join(",")
            ),
            &log,
        );
        b.push_str(" &\nb=$!\n");
        for (r, i) in away {
            b.push_str(&bounded(
                &format!("{r} --mission {} --id {i}", m.name),
                &log,
            ));
            b.push_str(" &\n");
        }
        b.push_str("wait $b; s=$?; wait; exit $s\n");
        vec![hosts.spawn(1, m, "rt-b0", &b)]
    } else {
        away.iter()
            .enumerate()
            .map(|(k, (r, i))| {
                let b = bounded(
                    &format!("{r} --mission {} --id {i} --connect {endpoint}", m.name),
                    &log,
                );
                hosts.spawn(1, m, &format!("rt-b{k}"), &b)
            })
            .collect()
    };
    assert_ok(world, 2 * MINUTE, "world's host", &log);
    let secs = t0.elapsed().as_secs_f64();
    for o in others {
        assert_ok(o, MINUTE, "remote host", &log);
    }
    if let Some(w) = watcher {
        assert_ok(w, MINUTE, "the watcher on the remote host", &log);
        let text = std::fs::read_to_string(&screen).expect("the watcher's screen");
        assert!(
            text.contains("mission finished") && text.contains(&m.name) && text.contains(" of "),
            "the remote watcher saw the mission to its end:\n{text}"
        );
    }
    (
        std::fs::read_to_string(json).expect("the world's report"),
        std::fs::read_to_string(dig).expect("the world's digests"),
        secs,
    )
}

/// The config of the mission `m`: a path, or config text written to a file of the mission's.
enum Config {
    Path(&'static str),
    Text(&'static str),
}

fn assert_same_across_hosts(
    test: &str,
    config: Config,
    seeds: &[(u64, Start, bool)],
    home: &[(&str, u32)],
    away: &[(&str, u32)],
) {
    if skip(test) {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new(test);
    let config = match config {
        Config::Path(p) => p.to_owned(),
        Config::Text(t) => {
            let p = m.path("config.toml");
            std::fs::write(&p, t).expect("writing the config");
            p.display().to_string()
        }
    };
    let config = config.as_str();
    for &(seed, start, watch) in seeds {
        let (jin, din, _) = inproc(&m, config, seed);
        let (jz, dz, secs) = across(&hosts, &m, (config, seed, start, watch), home, away);
        let how = match start {
            Start::Run => "hgmp run --remote",
            Start::ByHand => "by hand",
            Start::Bridge => "hgmp bridge for both remote agents",
        };
        eprintln!("{test}: {config} seed {seed} across two hosts ({how}) in {secs:.2} s");
        for (t, (a, b)) in din.lines().zip(dz.lines()).enumerate() {
            assert_eq!(
                a, b,
                "{config} seed {seed}: digests differ first at line {t}"
            );
        }
        assert_eq!(din.lines().count(), dz.lines().count(), "tick counts");
        assert!(jin == jz, "{config} seed {seed}: reports differ");
    }
    assert!(
        hosts.wait_empty(Duration::from_secs(5)),
        "processes left in the namespaces"
    );
    drop(hosts);
    // Nothing of the mission on this host's /dev/shm, in the runtime folders, or running.
    m.assert_clean();
    let mut rts: Vec<String> = (0..away.len()).map(|k| format!("rt-b{k}")).collect();
    rts.extend(["rt-a".into(), "rt-w".into()]);
    assert_rt_clean(&m, &rts.iter().map(String::as_str).collect::<Vec<_>>());
}

#[test]
fn paper_across_two_hosts_matches_inproc() {
    assert_same_across_hosts(
        "hosts-paper",
        Config::Path("config/paper.toml"),
        &[
            (1, Start::ByHand, true),
            (2, Start::Run, false),
            (3, Start::Bridge, false),
        ],
        &[("hunter", 0), ("hunter", 1), ("hunter", 2), ("gatherer", 0)],
        &[("gatherer", 1), ("hunter", 3)],
    );
}

#[test]
fn reference_across_two_hosts_matches_inproc() {
    assert_same_across_hosts(
        "hosts-reference",
        Config::Path("config/reference.toml"),
        &[
            (5, Start::Run, false),
            (6, Start::ByHand, false),
            (7, Start::ByHand, false),
        ],
        &[("hunter", 1), ("hunter", 2), ("hunter", 3), ("gatherer", 1)],
        &[("hunter", 0), ("gatherer", 0)],
    );
}

/// CBBA with three gatherers (the paper's setup otherwise, shorter).
const CBBA: &str = "allocator = \"cbba\"\n[agents]\ngatherers = 3\n[mission]\niterations = 300\n";

/// As [`CBBA`], on a network with latency and loss (SPEC section 12).
const CBBA_LOSSY: &str = "allocator = \"cbba\"\n[agents]\ngatherers = 3\n[mission]\niterations = 300\n\
    [comms]\nlatency_to_hunter = 1\nlatency_to_gatherer = 2\nloss = 0.1\n";

#[test]
fn cbba_with_gatherers_on_both_hosts_matches_inproc() {
    assert_same_across_hosts(
        "hosts-cbba",
        Config::Text(CBBA),
        &[
            (1, Start::ByHand, false),
            (2, Start::Bridge, false),
            (3, Start::Run, false),
        ],
        &[("hunter", 0), ("hunter", 1), ("hunter", 2), ("gatherer", 0)],
        &[("gatherer", 1), ("gatherer", 2), ("hunter", 3)],
    );
}

#[test]
fn cbba_across_two_hosts_on_an_imperfect_network_matches_inproc() {
    assert_same_across_hosts(
        "hosts-cbba-lossy",
        Config::Text(CBBA_LOSSY),
        &[(4, Start::ByHand, false), (5, Start::Bridge, false)],
        &[("hunter", 0), ("hunter", 1), ("gatherer", 1)],
        &[
            ("gatherer", 0),
            ("gatherer", 2),
            ("hunter", 2),
            ("hunter", 3),
        ],
    );
}
