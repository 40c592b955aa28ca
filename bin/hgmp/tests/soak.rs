//! The soak: random (mission, fault schedule) pairs drawn from a seed by the generator of the
//! engine's property test, each checked in-process at every tick, then run by `hgmp run
//! --transport inproc` and as processes (`hgmp run`: the launcher sends the planned signals),
//! every third also SIGKILLed from outside (an agent at a random moment, or the world). Each
//! must end byte-identical to the in-process run with exit code 0, or say how it differs (exit
//! 3 naming every lost agent, or exit 1 with the reason): never a lie, never a leftover.
//!
//! Bounded by default (`HGMP_SOAK_MISSIONS`, 30); `scripts/soak` runs it for minutes with the
//! release binary (`HGMP_SOAK_MINUTES`, `_SEED`, `_JOBS`, `_BIN`, and `_OUT`, where the config
//! of a failing pair is written, with what both runs left). RELIABILITY.md has the figures of a long run.

mod support;
// The engine tests' generator and check, shared (the soak uses only part of them).
#[allow(dead_code)]
#[path = "../../../crates/hgmp-engine/tests/support/fault_cases.rs"]
mod fault_cases;
#[allow(dead_code)]
#[path = "../../../crates/hgmp-engine/tests/support/missions.rs"]
mod missions;

use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use fault_cases::FaultCase;
use hgmp_model::faults::{Cut, FaultKind};
use hgmp_model::messages::AgentId;
use hgmp_model::world::World;
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use support::Mission;
use support::verdict::{Out, Verdict, judge};

/// Every process of a mission is given this long before it is killed and counted a failure.
const DEADLINE: Duration = Duration::from_secs(180);
/// When an outside kill comes, in ms after the launcher's start (0: as soon as the process
/// appears; the join takes some 50-300 ms).
const KILL_AT_MS: [u64; 7] = [0, 0, 50, 150, 300, 500, 800];
/// The pace of a mission killed from outside (ms a tick at least), so that kills land mid
/// mission too; it changes no result.
const KILLED_PACE_MS: &str = "4";

#[test]
fn random_fault_pairs_end_identical_or_say_why() {
    let s = Settings::from_env();
    let t = soak(&s);
    println!("{}", t.table(&s));
    assert!(
        t.planned > 0 && t.kills_tried > 0,
        "the soak tried no fault"
    );
    assert!(
        t.lies + t.failures + t.leftovers == 0,
        "the soak found {} lies, {} failures, {} leftovers; the pairs: {:?}",
        t.lies,
        t.failures,
        t.leftovers,
        t.files
    );
}

/// What the soak runs: from the environment.
struct Settings {
    seed: u64,
    /// Missions to run, unless `minutes` bounds it.
    missions: u64,
    minutes: Option<f64>,
    jobs: u64,
    out: PathBuf,
    /// The `hgmp` the missions run (`HGMP_SOAK_BIN`; this build's by default).
    exe: PathBuf,
}

impl Settings {
    fn from_env() -> Settings {
        fn var<T: std::str::FromStr>(key: &str) -> Option<T> {
            let text = std::env::var(key).ok()?;
            let hex = text.strip_prefix("0x").map(|h| u64::from_str_radix(h, 16));
            let text = match hex {
                Some(Ok(n)) => n.to_string(),
                _ => text,
            };
            Some(
                text.parse()
                    .unwrap_or_else(|_| panic!("{key}={text}: not a number")),
            )
        }
        Settings {
            seed: var("HGMP_SOAK_SEED").unwrap_or(0x5eed),
            missions: var("HGMP_SOAK_MISSIONS").unwrap_or(30),
            minutes: var("HGMP_SOAK_MINUTES"),
            jobs: var::<u64>("HGMP_SOAK_JOBS").unwrap_or(1).max(1),
            out: std::env::var_os("HGMP_SOAK_OUT")
                .map_or_else(|| support::repo().join("target/soak"), PathBuf::from),
            exe: std::env::var_os("HGMP_SOAK_BIN")
                .map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_hgmp")), PathBuf::from),
        }
    }
}

/// Run pairs from `jobs` threads until the missions or the minutes are done.
fn soak(s: &Settings) -> Tally {
    let (next, tally, start) = (
        AtomicU64::new(0),
        Mutex::new(Tally::default()),
        Instant::now(),
    );
    println!(
        "soak: seed {:#x}, {}, {} at a time",
        s.seed,
        s.minutes
            .map_or(format!("{} missions", s.missions), |m| format!(
                "{m} minutes"
            )),
        s.jobs
    );
    std::thread::scope(|scope| {
        for _ in 0..s.jobs {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let more = match s.minutes {
                        Some(m) => start.elapsed().as_secs_f64() < m * 60.0,
                        None => i < s.missions,
                    };
                    if !more {
                        break;
                    }
                    let (pair, refused) = draw(s.seed, i);
                    let ran = run(s, &pair);
                    println!("{}", ran.line(&pair));
                    let file = (ran.verdict.bad() || !ran.leftovers.is_empty())
                        .then(|| keep(s, &pair, &ran));
                    tally.lock().unwrap().add(&pair, &ran, refused, file);
                }
            });
        }
    });
    let mut t = tally.into_inner().unwrap();
    t.secs = start.elapsed().as_secs_f64();
    t
}

/// An outside SIGKILL: of the world or of an agent, that many ms after the start.
#[derive(Clone, Copy)]
struct Kill {
    agent: Option<AgentId>,
    at_ms: u64,
}

/// One drawn pair: its config text (the mission, `[restart]`, `[[faults]]`), the mission as
/// the config reads it, the number of planned fault events, and the outside kill.
struct Pair {
    seed: u64,
    index: u64,
    text: String,
    mission: hgmp_config::Mission,
    planned: usize,
    kill: Option<Kill>,
}

/// Pair `index` of `seed`; with the reasons of the draws refused before it (by the model or
/// the config: drawn again).
fn draw(seed: u64, index: u64) -> (Pair, Vec<String>) {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&index.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &bytes);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let strategy = fault_cases::case();
    let mut refused = Vec::new();
    let (text, mission) = loop {
        let case = strategy.new_tree(&mut runner).expect("a case").current();
        match config(&case) {
            Ok(found) => break found,
            Err(why) if refused.len() < 100 => refused.push(why),
            Err(why) => panic!("pair {index}: 100 draws refused, the last: {why}"),
        }
    };
    let p = &mission.params;
    let team = p.agents();
    let planned = hgmp_model::faults::schedule(&mission.faults, &team, p.iterations, p.seed).len();
    let mut d = Draw(seed ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let kill = (index % 3 == 2).then(|| Kill {
        // One in six of the outside kills is the world's.
        agent: (d.below(6) > 0).then(|| team[d.below(team.len() as u64) as usize]),
        at_ms: KILL_AT_MS[d.below(KILL_AT_MS.len() as u64) as usize],
    });
    let pair = Pair {
        seed,
        index,
        text,
        mission,
        planned,
        kill,
    };
    (pair, refused)
}

/// The config text of `case` and its mission as the config reads it; why not, if the model
/// or the config refuses it. A stop's duration is its `continue`, as in any config.
fn config(case: &FaultCase) -> Result<(String, hgmp_config::Mission), String> {
    // A config's seed is a TOML integer: at most i64::MAX.
    let mut p = case.params.clone();
    p.seed &= i64::MAX as u64;
    let p = &p;
    World::new(p).map_err(|e| format!("the model: {e}"))?;
    let mut text = String::from(
        "# A soak pair: `hgmp run --config THIS_FILE` runs it as processes, with `--transport \
         inproc` in-process.\n",
    );
    text.push_str(&hgmp_config::write::mission_text(p, "no.map"));
    let r = case.rule;
    let policy = if r.restart { "on-failure" } else { "never" };
    text.push_str(&format!(
        "\n[restart]\npolicy = \"{policy}\"\nmax = {}\nbackoff_ticks = {}\n",
        r.max, r.backoff_ticks
    ));
    for e in &case.schedule {
        text.push_str(&format!(
            "\n[[faults]]\nkind = \"{}\"\ntarget = \"{}\"\nat = {}\n",
            e.kind.name(),
            e.agent,
            e.tick
        ));
        if let Some(d) = e.duration {
            text.push_str(&format!("duration = {d}\n"));
        }
        if e.kind == FaultKind::Kill && e.phase != Cut::Observe {
            text.push_str(&format!("phase = \"{}\"\n", e.phase.name()));
        }
    }
    let mission = hgmp_config::parse_mission(&text, Path::new("."), &[])
        .map_err(|e| format!("the config: {e}"))?;
    if mission.params != *p {
        return Err(format!("the config reads back another mission:\n{text}"));
    }
    Ok((text, mission))
}

/// What running a pair gave.
struct Ran {
    verdict: Verdict,
    /// Whether the outside kill landed.
    killed: bool,
    leftovers: Vec<String>,
    secs: f64,
}

impl Ran {
    fn line(&self, pair: &Pair) -> String {
        let p = &pair.mission.params;
        let kill = match pair.kill {
            Some(k) => format!(
                ", outside kill {} at {} ms{}",
                k.agent.map_or("world".into(), |a| a.to_string()),
                k.at_ms,
                if self.killed { "" } else { " (missed)" }
            ),
            None => String::new(),
        };
        let verdict = match &self.verdict {
            Verdict::Identical => "identical".to_owned(),
            Verdict::Degraded(why) => format!("degraded, {why}"),
            Verdict::Lie(why) => format!("LIE: {why}"),
            Verdict::Failed(why) => format!("FAILED: {why}"),
        };
        let left = match self.leftovers.len() {
            0 => String::new(),
            n => format!("; LEFT {n}: {:?}", self.leftovers),
        };
        format!(
            "mission {:>5}: {:?} {}x{}, {} agents, {} ticks, {} planned{kill}: {verdict}{left} ({:.1} s)",
            pair.index,
            p.scheme,
            p.grid_width,
            p.grid_height,
            p.agents().len(),
            p.iterations,
            pair.planned,
            self.secs
        )
    }
}

/// Check `pair` in-process at every tick, run it in both transports, judge, look for
/// leftovers; what both runs left, for a bad pair, in the out folder.
fn run(s: &Settings, pair: &Pair) -> Ran {
    let exe = &s.exe;
    let t0 = Instant::now();
    let m = Mission::new(&format!("soak-{:x}-{}", pair.seed, pair.index));
    let cfg = m.path("pair.toml");
    std::fs::write(&cfg, &pair.text).expect("the pair's config written");
    let mut killed = false;
    let verdict = match every_tick(pair) {
        Err(why) => Verdict::Failed(format!("the every-tick check: {why}")),
        Ok(()) => match hgmp(&m, exe, &cfg, "inproc", None) {
            (inproc, _) if inproc.code != Some(0) => {
                Verdict::Failed(format!("in-process: {}", inproc.said()))
            }
            (inproc, _) => {
                let (ipc, landed) = hgmp(&m, exe, &cfg, "ipc", pair.kill);
                killed = landed;
                judge(&ipc, &inproc)
            }
        },
    };
    let leftovers = m.leftovers();
    if verdict.bad() || !leftovers.is_empty() {
        let dir = s.out.join(format!("pair-{:x}-{}", pair.seed, pair.index));
        std::fs::create_dir_all(&dir).expect("the pair's folder");
        for t in ["inproc", "ipc"] {
            for ext in ["json", "digests", "err"] {
                let f = format!("{t}.{ext}");
                let _ = std::fs::copy(m.path(&f), dir.join(f));
            }
        }
    }
    Ran {
        verdict,
        killed,
        leftovers,
        secs: t0.elapsed().as_secs_f64(),
    }
}

/// The engine's property check of the pair's plan (as the config makes it).
fn every_tick(pair: &Pair) -> Result<(), String> {
    let p = &pair.mission.params;
    let plan = hgmp_config::faults::plan(&pair.mission, &[], &p.agents());
    let world = World::new(p).map_err(|e| e.to_string())?;
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        fault_cases::check(p, world, plan);
    }))
    .map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

/// `hgmp run` (`exe`) of the config `cfg` in `transport`, killed from outside by `kill`; whether the
/// kill landed.
fn hgmp(m: &Mission, exe: &Path, cfg: &Path, transport: &str, kill: Option<Kill>) -> (Out, bool) {
    let file = |ext: &str| m.path(&format!("{transport}.{ext}"));
    for ext in ["json", "digests"] {
        let _ = std::fs::remove_file(file(ext));
    }
    let mut c = m.hgmp_at(exe);
    c.args(["run", "-q", "--transport", transport, "--mission", &m.name])
        .arg("--config")
        .arg(cfg)
        .arg("--json")
        .arg(file("json"))
        .arg("--digests")
        .arg(file("digests"))
        .stdout(File::create(file("out")).expect("a stdout file"))
        .stderr(File::create(file("err")).expect("a stderr file"))
        .process_group(0);
    if kill.is_some() {
        c.args(["--pace-ms", KILLED_PACE_MS]);
    }
    let mut child = c.spawn().expect("hgmp starts");
    let landed = kill.is_some_and(|k| kill_from_outside(m, &mut child, k));
    let end = Instant::now() + DEADLINE;
    let code = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break status.code();
        }
        if Instant::now() > end {
            // The whole process group: the launcher and what it started.
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .status();
            let _ = child.wait();
            // What the killed mission left (a failure already) goes, not into other tests.
            let _ = m.hgmp_at(exe).arg("clean").output();
            break Some(-1);
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut out = Out {
        code,
        json: std::fs::read_to_string(file("json")).ok(),
        digests: std::fs::read_to_string(file("digests")).ok(),
        stderr: std::fs::read_to_string(file("err")).unwrap_or_default(),
    };
    if code == Some(-1) {
        out.code = None;
        out.stderr
            .push_str(&format!("\nhung: killed after {DEADLINE:?}\n"));
    }
    (out, landed)
}

/// SIGKILL the process `k` names once its moment has come (or give up when the mission ends
/// first); whether a process was killed.
fn kill_from_outside(m: &Mission, child: &mut std::process::Child, k: Kill) -> bool {
    let index = k.agent.map(|a| format!("--id {} ", a.index));
    let words: Vec<&str> = match (&k.agent, &index) {
        (Some(a), Some(i)) => vec![a.role.name(), i.as_str()],
        _ => vec!["world", "--launched"],
    };
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) && matches!(child.try_wait(), Ok(None)) {
        if t0.elapsed() >= Duration::from_millis(k.at_ms)
            && let Some(pid) = find(m, &words)
        {
            let mut kill = Command::new("kill");
            kill.args(["-KILL", &pid.to_string()]);
            return kill.status().is_ok_and(|s| s.success());
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    false
}

/// The pid of the live process of `m` whose command line has all of `words`.
fn find(m: &Mission, words: &[&str]) -> Option<u32> {
    support::processes_naming(&m.name)
        .into_iter()
        .find(|p| words.iter().all(|w| p.contains(w)))
        .and_then(|p| p.trim_start_matches("pid ").split(':').next()?.parse().ok())
}

/// Write a bad pair's config (with what happened) where it can be run again; the file.
fn keep(s: &Settings, pair: &Pair, ran: &Ran) -> PathBuf {
    std::fs::create_dir_all(&s.out).expect("the soak's out folder");
    let file = s
        .out
        .join(format!("pair-{:x}-{}.toml", pair.seed, pair.index));
    let text = format!(
        "# {}\n# HGMP_SOAK_SEED={:#x}: mission {} of the soak.\n{}",
        ran.line(pair),
        pair.seed,
        pair.index,
        pair.text
    );
    std::fs::write(&file, text).expect("the pair written");
    file
}

/// The figures of a soak.
#[derive(Default)]
struct Tally {
    missions: u64,
    refused: u64,
    refusals: Vec<String>,
    planned: u64,
    kills_tried: u64,
    kills_landed: u64,
    world_kills: u64,
    identical: u64,
    degraded: u64,
    degraded_unkilled: u64,
    lies: u64,
    failures: u64,
    leftovers: u64,
    files: Vec<PathBuf>,
    secs: f64,
}

impl Tally {
    fn add(&mut self, pair: &Pair, ran: &Ran, refused: Vec<String>, file: Option<PathBuf>) {
        self.missions += 1;
        self.refused += refused.len() as u64;
        for why in refused {
            let short = why.lines().next().unwrap_or("").to_owned();
            if self.refusals.len() < 5 && !self.refusals.contains(&short) {
                self.refusals.push(short);
            }
        }
        self.planned += pair.planned as u64;
        if let Some(k) = pair.kill {
            self.kills_tried += 1;
            self.kills_landed += ran.killed as u64;
            self.world_kills += (ran.killed && k.agent.is_none()) as u64;
        }
        match &ran.verdict {
            Verdict::Identical => self.identical += 1,
            Verdict::Degraded(_) => {
                self.degraded += 1;
                self.degraded_unkilled += !ran.killed as u64;
            }
            Verdict::Lie(_) => self.lies += 1,
            Verdict::Failed(_) => self.failures += 1,
        }
        self.leftovers += ran.leftovers.len() as u64;
        self.files.extend(file);
    }

    fn table(&self, s: &Settings) -> String {
        let rows = [
            ("missions", self.missions.to_string()),
            (
                "draws refused",
                format!("{} (drawn again; {:?})", self.refused, self.refusals),
            ),
            ("planned faults", self.planned.to_string()),
            (
                "outside kills",
                format!(
                    "{} landed of {} tried ({} of the world)",
                    self.kills_landed, self.kills_tried, self.world_kills
                ),
            ),
            ("identical", self.identical.to_string()),
            (
                "degraded-and-named",
                format!(
                    "{} ({} without an outside kill)",
                    self.degraded, self.degraded_unkilled
                ),
            ),
            ("lies", self.lies.to_string()),
            ("failures", self.failures.to_string()),
            ("leftovers", self.leftovers.to_string()),
        ];
        let mut out = format!(
            "soak: seed {:#x}, {:.1} min, {} at a time\n",
            s.seed,
            self.secs / 60.0,
            s.jobs
        );
        for (k, v) in rows {
            out.push_str(&format!("  {k:<20} {v}\n"));
        }
        for f in &self.files {
            out.push_str(&format!("  rerun: hgmp run --config {}\n", f.display()));
        }
        out
    }
}

/// A small, seeded generator for the soak's own draws (xorshift64*).
struct Draw(u64);

impl Draw {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) % n
    }
}
