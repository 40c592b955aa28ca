//! Two "hosts" on one machine (issue 13): two network namespaces joined by a veth pair, each
//! process side with its own /dev/shm (`unshare --mount` and a fresh tmpfs), so that nothing
//! can pass through shared memory. Needs root and `ip`/`unshare`; [`skip`] says loudly when
//! they are missing (and fails under `HGMP_REQUIRE_ALL`). The [`Hosts`] guard kills what runs
//! in its namespaces and deletes them (which deletes the pair), on every path.

use super::{Mission, wait_with_watchdog};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Why this machine cannot make namespaces, if it cannot.
pub fn cannot() -> Option<String> {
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

/// True if `test` cannot run here: it then fails under `HGMP_REQUIRE_ALL`, else says why.
/// Where it can, the bridge it starts must be there and built from the sources as they are.
pub fn skip(test: &str) -> bool {
    match cannot() {
        Some(why) => {
            super::unmet(
                test,
                &format!("two network namespaces are needed ({why})"),
                "run as root with iproute2 and util-linux (scripts/setup installs them)",
            );
            true
        }
        None => {
            need_bridge(test);
            false
        }
    }
}

/// Panic unless the `hgmp-bridge` beside the `hgmp` under test is built from these sources.
pub fn need_bridge(test: &str) {
    if let Some(why) = bridge_unusable() {
        panic!(
            "{test}: {why}: `cargo build -p hgmp-bridge` (the two-host tests run the \
             bridge beside the hgmp under test; `cargo test --workspace` builds both)"
        );
    }
}

/// The crates `hgmp-bridge` is built from (their `src`: a change there rebuilds the binary;
/// one elsewhere, a test or a manifest, may not).
const BRIDGE_SOURCES: [&str; 6] = [
    "bin/hgmp-bridge",
    "crates/hgmp-zenoh",
    "crates/hgmp-shm",
    "crates/hgmp-proto",
    "crates/hgmp-config",
    "crates/hgmp-model",
];

/// Why the `hgmp-bridge` beside the `hgmp` under test would not test these sources: missing,
/// or older than one of its files (a stale bridge would pass or fail for other code).
fn bridge_unusable() -> Option<String> {
    let exe = Path::new(env!("CARGO_BIN_EXE_hgmp")).with_file_name("hgmp-bridge");
    let Ok(built) = std::fs::metadata(&exe).and_then(|m| m.modified()) else {
        return Some(format!("there is no {}", exe.display()));
    };
    let repo = super::repo();
    let mut todo: Vec<std::path::PathBuf> = BRIDGE_SOURCES
        .iter()
        .map(|d| repo.join(d).join("src"))
        .collect();
    // Bounded: the few hundred source files of six crates.
    while let Some(p) = todo.pop() {
        let Ok(meta) = std::fs::metadata(&p) else {
            continue;
        };
        if meta.is_dir() {
            if let Ok(rd) = std::fs::read_dir(&p) {
                todo.extend(rd.filter_map(|e| e.ok()).map(|e| e.path()));
            }
        } else if meta.modified().is_ok_and(|t| t > built) {
            return Some(format!("{} is older than {}", exe.display(), p.display()));
        }
    }
    None
}

pub fn ip(args: &[&str]) -> Result<(), String> {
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

/// Two network namespaces and the veth pair between them.
pub struct Hosts {
    pub names: [String; 2],
    pub addrs: [String; 2],
    /// The two ends of the pair, in namespace 0 and 1.
    pub links: [String; 2],
    /// The namespaces this guard made (and so removes).
    made: Vec<String>,
}

impl Hosts {
    /// Names from this process's id and a counter: parallel runs and tests never clash.
    pub fn new() -> Result<Hosts, String> {
        use std::sync::atomic::{AtomicU32, Ordering};
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let pid = std::process::id();
        let names = [format!("hgmp-{pid}-{k}-a"), format!("hgmp-{pid}-{k}-b")];
        // The addresses exist only inside the namespaces; the third byte from the pid and the
        // counter, so that two test binaries' pairs do not look alike.
        let net = (pid.wrapping_mul(7).wrapping_add(k)) % 250;
        let addrs = [format!("10.213.{net}.1"), format!("10.213.{net}.2")];
        // Interface names have at most 15 bytes.
        let links = [format!("hg{k}a{pid}"), format!("hg{k}b{pid}")];
        // The guard exists before the first namespace, so that a failure halfway cleans up.
        let mut h = Hosts {
            names,
            addrs,
            links,
            made: Vec::new(),
        };
        for n in h.names.clone() {
            ip(&["netns", "add", &n])?;
            h.made.push(n);
        }
        let [va, vb] = h.links.clone();
        ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb])?;
        for (i, v) in [&va, &vb].into_iter().enumerate() {
            let n = &h.names[i];
            ip(&["link", "set", v, "netns", n])?;
            let addr = format!("{}/24", h.addrs[i]);
            ip(&["-n", n, "addr", "add", &addr, "dev", v])?;
            ip(&["-n", n, "link", "set", v, "up"])?;
            ip(&["-n", n, "link", "set", "lo", "up"])?;
        }
        Ok(h)
    }

    /// The world's host's endpoint.
    pub fn endpoint(&self, proto: &str) -> String {
        format!("{proto}/{}:7447", self.addrs[0])
    }

    /// Bring host `i`'s end of the pair down (a partition) or up again.
    pub fn link(&self, i: usize, up: bool) -> Result<(), String> {
        let state = if up { "up" } else { "down" };
        ip(&["-n", &self.names[i], "link", "set", &self.links[i], state])
    }

    /// `script` run by sh in namespace `i`, in a mount namespace of its own with a fresh
    /// /dev/shm; `$HGMP` is the binary, `$HGMP_RUNTIME_DIR` the mission's folder `rt`.
    pub fn spawn(&self, i: usize, m: &Mission, rt: &str, script: &str) -> Child {
        let script = format!("mount -t tmpfs tmpfs /dev/shm || exit 97\n{script}");
        Command::new("ip")
            .args(["netns", "exec", &self.names[i], "unshare", "--mount"])
            .args(["sh", "-c"])
            .arg(script)
            .env("HGMP", env!("CARGO_BIN_EXE_hgmp"))
            .env("HGMP_RUNTIME_DIR", m.dir.path().join(rt))
            .current_dir(super::repo())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("ip netns exec starts")
    }

    /// As [`Self::spawn`], and when `script` ends, its private /dev/shm must be empty (exit 96
    /// and the names on standard error otherwise): nothing of the mission left on that host.
    pub fn spawn_shm_checked(&self, i: usize, m: &Mission, rt: &str, script: &str) -> Child {
        let quoted = script.replace('\'', "'\\''");
        let checked = format!(
            "sh -c '{quoted}'\ns=$?\nleft=$(ls -A /dev/shm)\n\
             if [ -n \"$left\" ]; then echo \"left in /dev/shm: $left\" >&2; exit 96; fi\nexit $s\n"
        );
        self.spawn(i, m, rt, &checked)
    }

    /// Process ids still running in the namespaces.
    pub fn pids(&self) -> Vec<String> {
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

    /// Wait (at most `timeout`) until nothing runs in the namespaces.
    pub fn wait_empty(&self, timeout: Duration) -> bool {
        let end = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < end {
            if self.pids().is_empty() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        self.pids().is_empty()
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

pub fn output(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A shell line that runs `hgmp ARGS` bounded by `timeout`, its standard error to `log`.
pub fn bounded(args: &str, log: &Path) -> String {
    format!(
        "timeout -s KILL 120 \"$HGMP\" {args} 2>>{} >/dev/null",
        log.display()
    )
}

/// Wait for `child` (at most `timeout`) and assert it succeeded; `what` and `log` say whose.
pub fn assert_ok(child: Child, timeout: Duration, what: &str, log: &Path) -> Output {
    let o = wait_with_watchdog(child, timeout);
    let logs = std::fs::read_to_string(log).unwrap_or_default();
    assert!(o.status.success(), "{what}: {}\nlogs: {logs}", output(&o));
    o
}

/// Nothing of `m` left in the runtime folders `rts` (this host's /dev/shm is
/// [`Mission::assert_clean`]'s).
pub fn assert_rt_clean(m: &Mission, rts: &[&str]) {
    for rt in rts {
        let dir = m.dir.path().join(rt);
        let left: Vec<_> = std::fs::read_dir(&dir)
            .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        assert!(left.is_empty(), "{} left: {left:?}", dir.display());
    }
}

/// The mission of `config` and `seed` in-process: (report, digests, seconds).
pub fn inproc(m: &Mission, config: &str, seed: u64) -> (String, String, f64) {
    let (json, dig) = (m.path("in.json"), m.path("in.dig"));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", "inproc", "--mission", &m.name])
        .args(["--config", config, "--seed", &seed.to_string()])
        .arg("--json")
        .arg(&json)
        .arg("--digests")
        .arg(&dig);
    let start = Instant::now();
    let o = super::watchdog(c, Duration::from_secs(60));
    assert!(o.status.success(), "inproc: {}", output(&o));
    (
        std::fs::read_to_string(json).unwrap(),
        std::fs::read_to_string(dig).unwrap(),
        start.elapsed().as_secs_f64(),
    )
}
