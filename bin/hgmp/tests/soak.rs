//! A randomized soak, bounded in time: missions whose agents are SIGKILLed from outside at
//! random moments (as soon as the process appears, during the join, right after it, mid
//! mission), with and without restarts. Every mission must end either byte-identical to the
//! in-process run with exit code 0, or say how it differs (exit code 3 and `degraded`, or exit
//! code 1 and an incomplete report or the reason it could not start), name each agent it lost,
//! lose and duplicate no task, and leave nothing behind.
//!
//! `HGMP_SOAK_MISSIONS` (default 8) sets the number of missions; `HGMP_SOAK_SEED` the draw.
//! RELIABILITY.md has the figures of a long run.

mod support;

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use support::{Mission, PAPER_TEAM, wait_with_watchdog, watchdog};

const T: Duration = Duration::from_secs(120);
const ITERATIONS: &str = "mission.iterations=300";
const SEEDS: u64 = 3;

/// A small, seeded generator for the test's own draws (xorshift64*).
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn env_u64(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The pid of the live process of `m` whose command line has all of `words`.
fn find(m: &Mission, words: &[&str]) -> Option<u32> {
    support::processes_naming(&m.name)
        .into_iter()
        .find(|p| words.iter().all(|w| p.contains(w)))
        .and_then(|p| p.trim_start_matches("pid ").split(':').next()?.parse().ok())
}

#[test]
fn random_outside_kills_never_give_a_silent_wrong_result() {
    let missions = env_u64("HGMP_SOAK_MISSIONS", 8);
    let mut draw = Draw(env_u64("HGMP_SOAK_SEED", 0x5eed) | 1);
    let scratch = Mission::new("soak-inproc");
    let want: Vec<(String, String)> = (0..SEEDS)
        .map(|seed| {
            let (j, d) = (scratch.path("j"), scratch.path("d"));
            let mut c = scratch.hgmp();
            c.args(["run", "-q", "--transport", "inproc", "--set", ITERATIONS])
                .args(["--seed", &seed.to_string(), "--json"])
                .arg(&j)
                .arg("--digests")
                .arg(&d);
            assert!(watchdog(c, T).status.success());
            (
                std::fs::read_to_string(&j).unwrap(),
                std::fs::read_to_string(&d).unwrap(),
            )
        })
        .collect();
    let mut outcomes: BTreeMap<&str, u32> = BTreeMap::new();
    let mut kills = 0;
    let started = Instant::now();
    for i in 0..missions {
        let m = Mission::new(&format!("soak-{i}"));
        let seed = draw.below(SEEDS);
        let restart = draw.below(2) == 1;
        let (role, id) = PAPER_TEAM[draw.below(6) as usize];
        // 0: the moment its process appears; else that many ms after the start (the join
        // takes some 50-300 ms here, a debug mission of 300 ticks 1-3 s).
        let at_ms = [0, 0, 50, 200, 600, 1000, 1500, 2500][draw.below(8) as usize];
        let (j, d) = (m.path("ipc.json"), m.path("ipc.digests"));
        let mut c = m.hgmp();
        c.args(["run", "-q", "--mission", &m.name, "--set", ITERATIONS])
            .args(["--seed", &seed.to_string(), "--json"])
            .arg(&j)
            .arg("--digests")
            .arg(&d)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        if restart {
            c.args(["--restart", "on-failure"]);
        }
        let run = c.spawn().unwrap();
        let t0 = Instant::now();
        let words = [role, &format!("--id {id}")[..]];
        let mut killed = false;
        while t0.elapsed() < Duration::from_secs(5) {
            if t0.elapsed() >= Duration::from_millis(at_ms)
                && let Some(pid) = find(&m, &words)
            {
                Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .status()
                    .unwrap();
                killed = true;
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        kills += killed as u32;
        let o = wait_with_watchdog(run, T);
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        let what = format!(
            "mission {i} (seed {seed}, restart {restart}, {role}:{id} at {at_ms} ms, killed {killed}): {stderr}"
        );
        let report: Option<serde_json::Value> = std::fs::read_to_string(&j)
            .ok()
            .map(|t| serde_json::from_str(&t).unwrap());
        if let Some(r) = &report {
            assert_eq!(r["tasks"]["lost"], 0, "{what}");
            assert_eq!(r["tasks"]["duplicated"], 0, "{what}");
            assert_eq!(r["tasks"]["invariant_breaks"], 0, "{what}");
            // Every agent the mission lost is named, with the tick.
            for a in r["agents"].as_array().unwrap() {
                if let Some(t) = a["lost_at"].as_u64() {
                    let name = format!(
                        "{}:{} lost in tick {t}",
                        a["role"].as_str().unwrap(),
                        a["id"]
                    );
                    let named = r["degraded"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .any(|d| d.as_str().unwrap().starts_with(&name));
                    assert!(named, "{what}: {name} not in {}", r["degraded"]);
                }
            }
        }
        let outcome = match o.status.code() {
            Some(0) => {
                let (json, dig) = &want[seed as usize];
                assert_eq!(&std::fs::read_to_string(&j).unwrap(), json, "{what}");
                assert_eq!(&std::fs::read_to_string(&d).unwrap(), dig, "{what}");
                if killed {
                    "identical (killed, recovered before it mattered)"
                } else {
                    "identical (no kill landed)"
                }
            }
            Some(3) => {
                let r = report.as_ref().expect("a degraded mission has its report");
                assert_eq!(r["complete"], true, "{what}");
                assert!(!r["degraded"].as_array().unwrap().is_empty(), "{what}");
                assert_ne!(
                    &std::fs::read_to_string(&j).unwrap(),
                    &want[seed as usize].0,
                    "{what}"
                );
                "degraded (exit 3)"
            }
            Some(1) => match &report {
                Some(r) => {
                    assert_eq!(r["complete"], false, "{what}");
                    assert!(!r["degraded"].as_array().unwrap().is_empty(), "{what}");
                    "incomplete (exit 1)"
                }
                None => {
                    assert!(stderr.contains("died before the mission started"), "{what}");
                    "refused to start (exit 1)"
                }
            },
            other => panic!("{what}: exit {other:?}"),
        };
        *outcomes.entry(outcome).or_default() += 1;
        m.assert_clean();
    }
    println!(
        "soak: {missions} missions, {kills} kills, {:.1} s: {outcomes:?}",
        started.elapsed().as_secs_f64()
    );
}
