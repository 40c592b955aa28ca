//! Agents on two hosts (issue 13): two network namespaces joined by a veth pair stand in for two
//! machines, and every process side has its own /dev/shm (`unshare --mount` and a fresh tmpfs),
//! so that nothing can pass through shared memory. The world and some agents run in one, the
//! others in the other, talking over Zenoh TCP; the report and the per-tick digests must be the
//! bytes of the in-process run of the same config and seed.
//!
//! Needs root and `ip`/`unshare` (CI runs as root); otherwise each test says loudly that it is
//! skipped. Every namespace and link it makes is removed by a guard, on every path.

mod support;

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use support::{Mission, wait_with_watchdog, watchdog};

const MINUTE: Duration = Duration::from_secs(60);

/// Why this machine cannot make namespaces, if it cannot.
fn cannot() -> Option<String> {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let root = status
        .lines()
        .any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0"));
    if !root {
        return Some("not root".into());
    }
    for tool in ["ip", "unshare", "timeout", "sh"] {
        let found = Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !found {
            return Some(format!("no `{tool}` on PATH"));
        }
    }
    None
}

fn skip(test: &str) -> bool {
    match cannot() {
        Some(why) => {
            eprintln!(
                "SKIPPED {test}: two network namespaces are needed ({why}); CI runs this as root"
            );
            true
        }
        None => false,
    }
}

fn ip(args: &[&str]) -> Result<(), String> {
    let o = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| e.to_string())?;
    if o.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr)
        ))
    }
}

/// Two network namespaces and the veth pair between them; dropping it kills what runs in them
/// and deletes them (which deletes the pair).
struct Hosts {
    names: [String; 2],
    addrs: [String; 2],
    /// The namespaces this guard made (and so removes).
    made: Vec<String>,
}

impl Hosts {
    /// Names from this process's id and a counter: parallel runs and tests never clash.
    fn new() -> Result<Hosts, String> {
        use std::sync::atomic::{AtomicU32, Ordering};
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let pid = std::process::id();
        let names = [format!("hgmp-{pid}-{k}-a"), format!("hgmp-{pid}-{k}-b")];
        // The addresses exist only inside the namespaces.
        let addrs = [format!("10.213.{k}.1"), format!("10.213.{k}.2")];
        // The guard exists before the first namespace, so that a failure halfway cleans up.
        let mut h = Hosts {
            names,
            addrs,
            made: Vec::new(),
        };
        // Interface names have at most 15 bytes.
        let (va, vb) = (format!("hg{k}a{pid}"), format!("hg{k}b{pid}"));
        for n in h.names.clone() {
            ip(&["netns", "add", &n])?;
            h.made.push(n);
        }
        ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb])?;
        for (i, v) in [&va, &vb].into_iter().enumerate() {
            let n = &h.names[i];
            ip(&["link", "set", v, "netns", n])?;
            ip(&[
                "-n",
                n,
                "addr",
                "add",
                &format!("{}/24", h.addrs[i]),
                "dev",
                v,
            ])?;
            ip(&["-n", n, "link", "set", v, "up"])?;
            ip(&["-n", n, "link", "set", "lo", "up"])?;
        }
        Ok(h)
    }

    /// `script` run by sh in namespace `i`, in a mount namespace of its own with a fresh
    /// /dev/shm; `$HGMP` is the binary.
    fn spawn(&self, i: usize, m: &Mission, rt: &str, script: &str) -> Child {
        let script = format!("mount -t tmpfs tmpfs /dev/shm || exit 97\n{script}");
        Command::new("ip")
            .args([
                "netns",
                "exec",
                &self.names[i],
                "unshare",
                "--mount",
                "sh",
                "-c",
            ])
            .arg(script)
            .env("HGMP", env!("CARGO_BIN_EXE_hgmp"))
            .env("HGMP_RUNTIME_DIR", m.dir.path().join(rt))
            .current_dir(support::repo())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("ip netns exec starts")
    }

    /// Process ids still running in the namespaces.
    fn pids(&self) -> Vec<String> {
        let mut out = Vec::new();
        for n in &self.made {
            if let Ok(o) = Command::new("ip").args(["netns", "pids", n]).output() {
                out.extend(
                    String::from_utf8_lossy(&o.stdout)
                        .split_whitespace()
                        .map(String::from),
                );
            }
        }
        out
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        // Bounded: a few rounds of SIGKILL to whatever still runs in the namespaces.
        for _ in 0..20 {
            let pids = self.pids();
            if pids.is_empty() {
                break;
            }
            let _ = Command::new("kill").arg("-9").args(&pids).status();
            std::thread::sleep(Duration::from_millis(50));
        }
        for n in &self.made {
            let _ = Command::new("ip")
                .args(["netns", "del", n])
                .stderr(Stdio::null())
                .status();
        }
    }
}

fn output(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A shell line that runs `hgmp ARGS` bounded by `timeout`, its standard error to `log`.
fn bounded(args: &str, log: &Path) -> String {
    format!(
        "timeout -s KILL 120 \"$HGMP\" {args} 2>>{} >/dev/null",
        log.display()
    )
}

/// The mission with `config` and `seed` across two hosts: world and `home` agents in the
/// first namespace, each of `away` in the second (each its own process, with its own bridge
/// and /dev/shm). Returns (report, digests, seconds).
fn across(
    hosts: &Hosts,
    m: &Mission,
    config: &str,
    seed: u64,
    home: &[(&str, u32)],
    away: &[(&str, u32)],
) -> (String, String, f64) {
    let (json, dig) = (
        m.path(&format!("{seed}.json")),
        m.path(&format!("{seed}.dig")),
    );
    let log = m.path(&format!("{seed}.log"));
    let endpoint = format!("tcp/{}:7447", hosts.addrs[0]);
    let remote: Vec<String> = away.iter().map(|(r, i)| format!("{r}:{i}")).collect();
    let mut a = bounded(
        &format!(
            "world --mission {} --config {config} --seed {seed} --listen {endpoint} --remote {} --json {} --digests {}",
            m.name,
            remote.join(","),
            json.display(),
            dig.display()
        ),
        &log,
    );
    a.push_str(" &\nw=$!\n");
    for (r, i) in home {
        a.push_str(&bounded(
            &format!("{r} --mission {} --id {i}", m.name),
            &log,
        ));
        a.push_str(" &\n");
    }
    a.push_str("wait $w; s=$?; wait; exit $s\n");
    let start = Instant::now();
    let world = hosts.spawn(0, m, "rt-a", &a);
    let others: Vec<Child> = away
        .iter()
        .enumerate()
        .map(|(k, (r, i))| {
            let b = bounded(
                &format!("{r} --mission {} --id {i} --connect {endpoint}", m.name),
                &log,
            );
            hosts.spawn(1, m, &format!("rt-b{k}"), &b)
        })
        .collect();
    let w = wait_with_watchdog(world, 2 * MINUTE);
    let secs = start.elapsed().as_secs_f64();
    let log_text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        w.status.success(),
        "world's host: {}\nlogs: {log_text}",
        output(&w)
    );
    for o in others {
        let o = wait_with_watchdog(o, MINUTE);
        assert!(
            o.status.success(),
            "remote host: {}\nlogs: {log_text}",
            output(&o)
        );
    }
    (
        std::fs::read_to_string(json).expect("the world's report"),
        std::fs::read_to_string(dig).expect("the world's digests"),
        secs,
    )
}

fn inproc(m: &Mission, config: &str, seed: u64) -> (String, String, f64) {
    let (json, dig) = (m.path("in.json"), m.path("in.dig"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--mission", &m.name])
        .args(["--config", config, "--seed", &seed.to_string()])
        .arg("--json")
        .arg(&json)
        .arg("--digests")
        .arg(&dig);
    let start = Instant::now();
    let o = watchdog(c, MINUTE);
    assert!(o.status.success(), "inproc: {}", output(&o));
    (
        std::fs::read_to_string(json).unwrap(),
        std::fs::read_to_string(dig).unwrap(),
        start.elapsed().as_secs_f64(),
    )
}

fn assert_same_across_hosts(
    test: &str,
    config: &str,
    seeds: &[u64],
    home: &[(&str, u32)],
    away: &[(&str, u32)],
) {
    if skip(test) {
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new(test);
    for &seed in seeds {
        let (jin, din, _) = inproc(&m, config, seed);
        let (jz, dz, secs) = across(&hosts, &m, config, seed, home, away);
        eprintln!("{test}: {config} seed {seed} across two hosts in {secs:.2} s");
        for (t, (a, b)) in din.lines().zip(dz.lines()).enumerate() {
            assert_eq!(
                a, b,
                "{config} seed {seed}: digests differ first at line {t}"
            );
        }
        assert_eq!(din.lines().count(), dz.lines().count(), "tick counts");
        assert!(jin == jz, "{config} seed {seed}: reports differ");
    }
    assert!(hosts.pids().is_empty(), "processes left in the namespaces");
    drop(hosts);
    // Nothing of the mission on this host's /dev/shm, in the runtime folders, or running.
    m.assert_clean();
    for rt in ["rt-a", "rt-b0", "rt-b1"] {
        let dir = m.dir.path().join(rt);
        let left: Vec<_> = std::fs::read_dir(&dir)
            .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        assert!(left.is_empty(), "{} left: {left:?}", dir.display());
    }
}

#[test]
fn paper_across_two_hosts_matches_inproc() {
    assert_same_across_hosts(
        "hosts-paper",
        "config/paper.toml",
        &[1, 2],
        &[("hunter", 0), ("hunter", 1), ("hunter", 2), ("gatherer", 0)],
        &[("gatherer", 1), ("hunter", 3)],
    );
}

#[test]
fn reference_across_two_hosts_matches_inproc() {
    assert_same_across_hosts(
        "hosts-reference",
        "config/reference.toml",
        &[5],
        &[("hunter", 1), ("hunter", 2), ("hunter", 3), ("gatherer", 1)],
        &[("hunter", 0), ("gatherer", 0)],
    );
}
