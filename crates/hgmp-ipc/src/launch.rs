//! The launcher behind `hgmp run`: starts the world server and one process per agent from the
//! same executable, follows the world's progress, collects its report, and makes sure nothing is
//! left: no child process, no shared-memory file, no runtime directory of the mission.

use crate::env::{MissionEnv, runtime_root};
use crate::error::IpcError;
use crate::inject::{self, AgentChild, Journal};
use crate::slots;
use crate::supervise::{self, WorldLine};
use hgmp_model::faults::{self, FaultEvent, FaultKind, FaultSpec};
use hgmp_model::messages::AgentId;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};
use tracing::info;

/// What to launch.
#[derive(Clone, Debug)]
pub struct LaunchArgs {
    /// The `hgmp` executable to start the processes from.
    pub exe: PathBuf,
    pub mission: Option<String>,
    pub config: Option<PathBuf>,
    pub overrides: Vec<String>,
    pub log_dir: Option<PathBuf>,
    /// Faults beyond the config's `[[faults]]` (`hgmp run --fault`).
    pub faults: Vec<FaultSpec>,
    /// Ticks after which the world also writes its report (`Launched::snapshots`).
    pub snapshots: Vec<u32>,
    /// `never`, `on-failure` or `always`: the restart policy of every agent, instead of the
    /// config's `[restart] policy` (its per-agent rules still apply).
    pub restart: Option<String>,
    /// More arguments for the world process (`--record FILE`, `--pace-ms MS`).
    pub world_args: Vec<String>,
}

/// One line of the world's progress (`--progress` output).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    pub tick: u32,
    pub iterations: u32,
    pub gathered: u32,
    pub eta_t: f64,
}

impl Progress {
    /// The line the world prints.
    pub fn line(&self) -> String {
        format!(
            "progress {} {} {} {}",
            self.tick, self.iterations, self.gathered, self.eta_t
        )
    }

    pub fn parse(line: &str) -> Option<Progress> {
        let mut it = line.strip_prefix("progress ")?.split(' ');
        Some(Progress {
            tick: it.next()?.parse().ok()?,
            iterations: it.next()?.parse().ok()?,
            gathered: it.next()?.parse().ok()?,
            eta_t: it.next()?.parse().ok()?,
        })
    }
}

/// What a launched mission produced.
#[derive(Clone, Debug)]
pub struct Launched {
    pub mission: String,
    /// The world's JSON report, as it wrote it.
    pub report_json: String,
    pub digests: String,
    /// What was left of the mission after cleanup (should be empty).
    pub leftovers: Vec<PathBuf>,
    /// The reports after the ticks of `LaunchArgs::snapshots` that the mission reached.
    pub snapshots: Vec<(u32, String)>,
    /// The world's exit status, if it failed (the report is then its last snapshot, or what
    /// it wrote when interrupted, marked incomplete).
    pub world_failed: Option<String>,
}

/// The world processes this launcher runs (several with `hgmp experiment --transport ipc`).
static WORLDS: Mutex<Vec<u32>> = Mutex::new(Vec::new());

/// Ctrl-C (SIGINT) and SIGTERM do not end the launcher: they are passed on to its worlds, which
/// stop at once, write what they measured (marked incomplete) and tell their agents to leave;
/// the launcher then collects the report and cleans up as after any mission. (Ctrl-C in a
/// terminal reaches every process of the group anyway.)
fn forward_interrupts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let set = ctrlc::set_handler(|| {
            let worlds = WORLDS.lock().map(|w| w.clone()).unwrap_or_default();
            for pid in worlds {
                let _ = nix::sys::signal::kill(
                    nix::unistd::Pid::from_raw(pid as i32),
                    nix::sys::signal::Signal::SIGINT,
                );
            }
        });
        if let Err(e) = set {
            tracing::warn!("cannot handle Ctrl-C: {e}");
        }
    });
}

/// Child processes that are killed and reaped when dropped, whatever happened.
struct Children(Vec<(String, Child)>);

impl Children {
    /// Wait up to `grace` for every child to exit by itself, then kill the rest.
    fn finish(&mut self, grace: Duration) {
        let end = Instant::now() + grace;
        for (name, c) in &mut self.0 {
            loop {
                match c.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() {
                            tracing::warn!("{name} exited with {status}");
                        }
                        break;
                    }
                    Ok(None) if Instant::now() < end => {
                        std::thread::sleep(Duration::from_millis(5))
                    }
                    _ => {
                        tracing::warn!("{name} did not exit in time: killed");
                        let _ = c.kill();
                        let _ = c.wait();
                        break;
                    }
                }
            }
        }
        self.0.clear();
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        for (_, c) in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn log_args(dir: &Option<PathBuf>) -> Vec<String> {
    match dir {
        Some(d) => vec!["--log-dir".into(), d.display().to_string()],
        None => Vec::new(),
    }
}

/// Run a mission as processes: the world, then every agent; `on_progress` sees each tick.
/// With faults (`[[faults]]`, `LaunchArgs::faults`) or restarts (`[restart]`), the world runs
/// supervised: the launcher plays each tick's faults before the tick begins and restarts lost
/// agents by their rule (see `supervise` and `inject`).
pub fn launch(
    args: &LaunchArgs,
    mut on_progress: impl FnMut(Progress),
) -> Result<Launched, IpcError> {
    let name = args.mission.clone().unwrap_or_else(crate::env::unique_name);
    let env = MissionEnv::new(&name)?;
    let mut mission = match &args.config {
        Some(p) => hgmp_config::load_mission(p, &args.overrides)?,
        None => hgmp_config::parse_mission("", std::path::Path::new("."), &args.overrides)?,
    };
    if let Some(policy) = &args.restart {
        mission.restart.default.mode = hgmp_config::faults::RestartMode::from_name(policy)
            .ok_or_else(|| IpcError::Other(format!("unknown restart policy {policy:?}")))?;
    }
    let team = slots::agents(&mission.params);
    let specs: Vec<FaultSpec> = mission.faults.iter().chain(&args.faults).copied().collect();
    let schedule = faults::schedule(
        &specs,
        &team,
        mission.params.iterations,
        mission.params.seed,
    );
    let supervised = !schedule.is_empty() || mission.restart.any();
    let out = runtime_root().join(format!("{name}.out"));
    std::fs::create_dir_all(&out)
        .map_err(|e| IpcError::io(format!("creating {}", out.display()), e))?;
    let (report_path, digests_path) = (out.join("report.json"), out.join("digests.txt"));
    let mut journal = Journal::default();
    type Ran = (String, String, std::process::ExitStatus, Vec<(u32, String)>);
    let result = (|| -> Result<Ran, IpcError> {
        let mut world_cmd = Command::new(&args.exe);
        world_cmd
            .arg("world")
            .arg("--mission")
            .arg(&name)
            .arg("--progress");
        world_cmd
            .arg("--json")
            .arg(&report_path)
            .arg("--digests")
            .arg(&digests_path);
        for t in &args.snapshots {
            world_cmd.arg("--snapshot-at").arg(t.to_string());
        }
        if supervised {
            world_cmd.arg("--supervised").stdin(Stdio::piped());
        } else {
            world_cmd.stdin(Stdio::null());
        }
        if let Some(c) = &args.config {
            world_cmd.arg("--config").arg(c);
        }
        for o in &args.overrides {
            world_cmd.arg("--set").arg(o);
        }
        world_cmd
            .args(&args.world_args)
            .args(log_args(&args.log_dir))
            .stdout(Stdio::piped());
        let mut world = world_cmd
            .spawn()
            .map_err(|e| IpcError::io("starting the world process", e))?;
        let stdout = world.stdout.take().expect("piped");
        let mut to_world = world.stdin.take();
        let world_pid = world.id();
        forward_interrupts();
        if let Ok(mut w) = WORLDS.lock() {
            w.push(world_pid);
        }
        let mut children = Children(vec![("world".into(), world)]);
        let mut agents: Vec<AgentChild> = Vec::new();
        for &id in &team {
            agents.push(AgentChild {
                id,
                child: spawn_agent(args, &name, id, &schedule, 0)?,
                stopped: false,
                restarts: 0,
                restart_at: None,
            });
        }
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if let Some(p) = Progress::parse(&line) {
                on_progress(p);
                continue;
            }
            match WorldLine::parse(&line) {
                Some(WorldLine::Tick(t)) => {
                    let now: Vec<FaultEvent> =
                        schedule.iter().filter(|e| e.tick == t).copied().collect();
                    inject::play(&now, &mut agents, &mut journal);
                    let mut restarted = Vec::new();
                    for a in agents.iter_mut().filter(|a| a.restart_at == Some(t)) {
                        a.restart_at = None;
                        a.restarts += 1;
                        a.stopped = false;
                        info!(agent = %a.id, tick = t, restarts = a.restarts, "restarting");
                        a.child = spawn_agent(args, &name, a.id, &schedule, t)?;
                        restarted.push(a.id);
                        journal.restarts.push((a.id, t));
                    }
                    if let Some(w) = to_world.as_mut() {
                        // A world that is gone shows as the end of its output.
                        let _ = writeln!(w, "{}", supervise::go_line(t, &restarted));
                        let _ = w.flush();
                    }
                }
                Some(WorldLine::Lost { agent, tick, how }) => {
                    info!(%agent, tick, how, "the world lost an agent");
                    journal.losses.push((agent, tick, how, Instant::now()));
                    inject::lost(agent, tick, &mission.restart, &mut agents);
                }
                Some(WorldLine::Rejoined {
                    agent,
                    tick,
                    recovered,
                }) => journal.rejoins.push((agent, tick, recovered)),
                None => {}
            }
        }
        drop(to_world);
        let status = children.0[0]
            .1
            .wait()
            .map_err(|e| IpcError::io("waiting for the world", e))?;
        if let Ok(mut w) = WORLDS.lock() {
            w.retain(|&p| p != world_pid);
        }
        children.0.remove(0);
        // A stopped agent cannot hear the end of the mission: let it go on, then finish.
        for a in agents.iter_mut().filter(|a| a.stopped) {
            let _ = nix::sys::signal::kill(
                nix::unistd::Pid::from_raw(a.child.id() as i32),
                nix::sys::signal::Signal::SIGCONT,
            );
        }
        children
            .0
            .extend(agents.into_iter().map(|a| (a.id.to_string(), a.child)));
        // The world told the agents to finish; give them a moment, then make sure.
        children.finish(Duration::from_secs(5));
        let report_json = match std::fs::read_to_string(&report_path) {
            Ok(text) => text,
            // A world that was killed leaves its last snapshot (marked incomplete).
            Err(_) => std::fs::read_to_string(partial_path(&report_path)).map_err(|_| {
                IpcError::Other(format!(
                    "the world process of mission {name} failed ({status}) and left no report"
                ))
            })?,
        };
        let digests = std::fs::read_to_string(&digests_path).unwrap_or_default();
        let snapshots = args
            .snapshots
            .iter()
            .filter_map(|&t| {
                let text = std::fs::read_to_string(snapshot_path(&report_path, t));
                text.ok().map(|s| (t, s))
            })
            .collect();
        Ok((report_json, digests, status, snapshots))
    })();
    env.cleanup();
    let _ = std::fs::remove_dir_all(&out);
    let leftovers = env.leftovers();
    let (mut report_json, digests, status, mut snapshots) = result?;
    if supervised {
        let merged = |text: &str| -> Result<String, IpcError> {
            let mut report = hgmp_engine::output::from_json(text)
                .map_err(|e| IpcError::Other(format!("reading the world's report: {e}")))?;
            let upto = report.mission.ticks;
            inject::merge(&mut report, &journal, upto);
            Ok(hgmp_engine::output::to_json(&mission.params, &report))
        };
        report_json = merged(&report_json)?;
        for (_, s) in &mut snapshots {
            *s = merged(s)?;
        }
    }
    Ok(Launched {
        mission: name,
        report_json,
        digests,
        leftovers,
        snapshots,
        world_failed: (!status.success()).then(|| status.to_string()),
    })
}

/// `PATH.partial`: the snapshots `hgmp world --json PATH` writes as it goes.
pub fn partial_path(json: &std::path::Path) -> PathBuf {
    with_suffix(json, ".partial")
}

/// `PATH.tick-T`: the report after T ticks, which `hgmp world --snapshot-at T` writes.
pub fn snapshot_path(json: &std::path::Path, tick: u32) -> PathBuf {
    with_suffix(json, &format!(".tick-{tick}"))
}

fn with_suffix(path: &std::path::Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Start agent `id`; it plays the `crash` and `silence` faults of `schedule` after tick `from`.
fn spawn_agent(
    args: &LaunchArgs,
    mission: &str,
    id: AgentId,
    schedule: &[FaultEvent],
    from: u32,
) -> Result<Child, IpcError> {
    let mut cmd = Command::new(&args.exe);
    cmd.arg(id.role.name())
        .arg("--mission")
        .arg(mission)
        .arg("--id")
        .arg(id.index.to_string());
    for e in schedule.iter().filter(|e| e.agent == id && e.tick >= from) {
        match e.kind {
            FaultKind::Crash => {
                cmd.arg("--crash-at").arg(e.tick.to_string());
            }
            FaultKind::Silence => {
                cmd.arg("--silence")
                    .arg(format!("{}:{}", e.tick, e.duration.unwrap_or(1)));
            }
            _ => {}
        }
    }
    cmd.args(log_args(&args.log_dir))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .map_err(|e| IpcError::io(format!("starting {id}"), e))
}
