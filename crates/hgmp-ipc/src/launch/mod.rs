//! The launcher behind `hgmp run`: starts the world server and one process per agent from the
//! same executable, follows the world's progress, collects its report, and makes sure nothing is
//! left: no child process, no shared-memory file, no runtime directory of the mission.

use crate::error::IpcError;
use crate::inject::{self, AgentChild, Journal};
use crate::supervise::{self, WorldLine};
use hgmp_config::faults::RestartMode;
use hgmp_model::faults::{self, FaultEvent, FaultSpec};
use hgmp_model::messages::AgentId;
use hgmp_shm::{MissionEnv, runtime_root};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};
use tracing::{info, warn};

mod children;
mod pipe;

use children::{Children, Cleanup, Spawner, WORLDS, forward_interrupts, log_args};
use pipe::{FromWorld, WATCH, read_world, tell};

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
    /// More arguments for the world process (`--record FILE`, `--pace-ms MS`, and
    /// `--listen`/`--remote` for agents on other hosts).
    pub world_args: Vec<String>,
    /// Agents that join from other hosts (`hgmp run --remote`): not started here.
    pub remote: Vec<AgentId>,
    /// `--timings`: the launcher's own book (its `launch` and `spawned` marks), off by default.
    pub timings: crate::timings::Timings,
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
    /// With `--timings` (in `LaunchArgs::world_args`): the mission's measurements, this
    /// launcher's marks (`launch`, `spawned`) with the world's and the agents' books.
    pub timings: Option<crate::timings::Book>,
}

/// Run a mission as processes: the world, then (once it is ready) every agent; `on_progress`
/// sees each tick. The launcher watches every agent process from its start: one that exits is
/// reported to the world at once (`died`), even before it joined; before the mission starts
/// it is restarted by its `[restart]` rule, or the mission is stopped with the reason. With
/// faults (`[[faults]]`, `LaunchArgs::faults`) or restarts (`[restart]`), the world runs
/// supervised: the launcher plays each tick's faults before the tick begins and restarts lost
/// agents by their rule (see `supervise` and `inject`). The world's reports come over its
/// output: the launcher writes no file of its own.
pub fn launch(
    args: &LaunchArgs,
    mut on_progress: impl FnMut(Progress),
) -> Result<Launched, IpcError> {
    let name = args.mission.clone().unwrap_or_else(hgmp_shm::unique_name);
    let env = MissionEnv::new(&name)?;
    // A running mission of this name is refused before anything starts.
    hgmp_shm::MissionLock::check_free(&runtime_root(), &name)?;
    // However this ends, a panic included (a closed pipe while printing, say), the mission's
    // files go: its children are killed first (`Children`), then this cleans up.
    let _cleanup = Cleanup(&env);
    let mut mission = match &args.config {
        Some(p) => hgmp_config::load_mission(p, &args.overrides)?,
        None => hgmp_config::parse_mission("", std::path::Path::new("."), &args.overrides)?,
    };
    if let Some(policy) = &args.restart {
        mission.restart.default.mode = hgmp_config::faults::RestartMode::from_name(policy)
            .ok_or_else(|| IpcError::RestartPolicy(policy.clone()))?;
    }
    let team = mission.params.agents();
    // The agents this launcher starts (and plays faults on): not those of other hosts.
    let local: Vec<AgentId> = team
        .iter()
        .copied()
        .filter(|a| !args.remote.contains(a))
        .collect();
    crate::preflight::check(
        team.len() as u64,
        mission.params.memory_estimate().processes(),
    )?;
    let specs: Vec<FaultSpec> = mission.faults.iter().chain(&args.faults).copied().collect();
    let schedule = faults::schedule(
        &specs,
        &local,
        mission.params.iterations,
        mission.params.seed,
    );
    let supervised = !schedule.is_empty() || mission.restart.any();
    let mut journal = Journal::default();
    let spawner = Spawner {
        args,
        mission: &name,
        schedule: &schedule,
    };
    #[derive(Default)]
    struct Got {
        report: Option<String>,
        partial: Option<String>,
        digests: String,
        snapshots: Vec<(u32, String)>,
        timings: Option<String>,
    }
    let mut got = Got::default();
    let mut stop_reason: Option<String> = None;
    let result = (|| -> Result<std::process::ExitStatus, IpcError> {
        let mut world_cmd = Command::new(&args.exe);
        world_cmd
            .arg("world")
            .arg(format!("--mission={name}"))
            .arg("--launched")
            .arg("--progress");
        for t in &args.snapshots {
            world_cmd.arg("--snapshot-at").arg(t.to_string());
        }
        if supervised {
            world_cmd.arg("--supervised");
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
            .stdin(Stdio::piped())
            .stdout(Stdio::piped());
        let mut world = world_cmd
            .spawn()
            .map_err(|e| IpcError::io("starting the world process", e))?;
        let rx = read_world(world.stdout.take().expect("piped"));
        let mut to_world = world.stdin.take();
        let world_pid = world.id();
        forward_interrupts();
        if let Ok(mut w) = WORLDS.lock() {
            w.push(world_pid);
        }
        let mut children = Children(vec![("world".into(), world)]);
        let mut agents: Vec<AgentChild> = Vec::new();
        let mut started = false;
        let mut lost: Vec<AgentId> = Vec::new();
        let mut last_tick = 0;
        loop {
            let msg = match rx.recv_timeout(WATCH) {
                Ok(m) => Some(m),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => Some(FromWorld::End),
            };
            match msg {
                Some(FromWorld::End) => break,
                Some(FromWorld::Progress(p)) => on_progress(p),
                Some(FromWorld::Block(kind, text)) => match kind.as_str() {
                    "final" => got.report = Some(text),
                    "partial" => got.partial = Some(text),
                    "digests" => got.digests = text,
                    "timings" => got.timings = Some(text),
                    k => {
                        if let Some(t) = k.strip_prefix("tick-").and_then(|t| t.parse().ok()) {
                            got.snapshots.push((t, text));
                        }
                    }
                },
                Some(FromWorld::Line(WorldLine::Ready)) if agents.is_empty() => {
                    for &id in &local {
                        let child = spawner.agent(id, 0)?;
                        agents.push(AgentChild::new(id, child));
                    }
                    args.timings.mark("spawned");
                }
                Some(FromWorld::Line(WorldLine::Started)) => {
                    started = true;
                    for a in &mut agents {
                        a.joined = true;
                    }
                }
                Some(FromWorld::Line(WorldLine::Tick(t))) => {
                    last_tick = t;
                    let now: Vec<FaultEvent> =
                        schedule.iter().filter(|e| e.tick == t).copied().collect();
                    inject::play(&now, &mut agents, &mut journal);
                    // The processes the faults ended are the world's to know before the tick.
                    stop_reason = stop_reason.take().or(watch(
                        &mut agents,
                        &mut to_world,
                        (started, t),
                        &mission.restart,
                        &spawner,
                        &mut journal,
                    )?);
                    let mut restarted = Vec::new();
                    for a in agents.iter_mut().filter(|a| a.restart_at == Some(t)) {
                        a.restart_at = None;
                        a.restarts += 1;
                        a.stopped = false;
                        info!(agent = %a.id, tick = t, restarts = a.restarts, "restarting");
                        a.respawn(spawner.agent(a.id, t)?);
                        restarted.push(a.id);
                        journal.restarts.push((a.id, t));
                    }
                    let none_back = agents
                        .iter()
                        .all(|a| lost.contains(&a.id) && a.restart_at.is_none());
                    // Agents of other hosts may still be there, or come back: the world decides.
                    if none_back
                        && restarted.is_empty()
                        && !agents.is_empty()
                        && args.remote.is_empty()
                        && stop_reason.is_none()
                    {
                        let why = "every agent was lost and none will be restarted";
                        tell(&mut to_world, &supervise::stop_line(why));
                        stop_reason = Some(why.to_owned());
                    } else {
                        tell(&mut to_world, &supervise::go_line(t, &restarted));
                    }
                }
                Some(FromWorld::Line(WorldLine::Lost { agent, tick, how })) => {
                    info!(%agent, tick, how, "the world lost an agent");
                    journal.losses.push((agent, tick, how, Instant::now()));
                    if !lost.contains(&agent) {
                        lost.push(agent);
                    }
                    inject::lost(agent, tick, &mission.restart, &mut agents);
                }
                Some(FromWorld::Line(WorldLine::Rejoined {
                    agent,
                    tick,
                    recovered,
                })) => {
                    lost.retain(|a| *a != agent);
                    if let Some(a) = agents.iter_mut().find(|a| a.id == agent) {
                        a.joined = true;
                    }
                    journal.rejoins.push((agent, tick, recovered));
                }
                Some(FromWorld::Line(_)) | None => {}
            }
            stop_reason = stop_reason.take().or(watch(
                &mut agents,
                &mut to_world,
                (started, last_tick),
                &mission.restart,
                &spawner,
                &mut journal,
            )?);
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
        // The world told the agents to finish; give them a moment, then make sure. After a
        // failed world, agents that never joined wait for nothing: a short moment only.
        let grace = if status.success() { 5000 } else { 500 };
        children.finish(Duration::from_millis(grace));
        Ok(status)
    })();
    env.cleanup_after_world();
    let leftovers = env.leftovers();
    let status = result?;
    // A world that was killed leaves its last snapshot (marked incomplete).
    let Some(mut report_json) = got.report.or(got.partial) else {
        return Err(match stop_reason {
            Some(why) => IpcError::Stopped(format!("mission {name} stopped: {why}")),
            None => IpcError::WorldFailed { name, status },
        });
    };
    let mut snapshots = got.snapshots;
    if supervised {
        let merged = |text: &str| -> Result<String, IpcError> {
            let mut report = hgmp_engine::output::from_json(text).map_err(IpcError::WorldReport)?;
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
        digests: got.digests,
        leftovers,
        snapshots,
        world_failed: (!status.success()).then(|| status.to_string()),
        timings: got.timings.map(|text| {
            let mut book = args.timings.take();
            match crate::timings::Book::from_json(&text) {
                Ok(world) => book.merge(world),
                Err(e) => tracing::warn!("the world's timings do not read: {e}"),
            }
            book
        }),
    })
}

/// Look at every agent process: one that exited is reported to the world (`died`). Before the
/// mission starts, it is restarted at once by its rule, or the mission is stopped; a restarted
/// process that died before it joined is restarted again by its rule (the world, which never
/// had it, will not report it lost). Returns why it stopped the mission, if it did.
fn watch(
    agents: &mut [AgentChild],
    to_world: &mut Option<std::process::ChildStdin>,
    (started, tick): (bool, u32),
    restart: &hgmp_config::faults::Restart,
    spawner: &Spawner<'_>,
    journal: &mut Journal,
) -> Result<Option<String>, IpcError> {
    let mut stopped = None;
    for i in 0..agents.len() {
        let Some(status) = agents[i].exited_now() else {
            continue;
        };
        let (id, pid) = (agents[i].id, agents[i].child.id());
        tell(to_world, &supervise::died_line(id, pid));
        if !started {
            let rule = restart.rule(id);
            let wanted = match rule.mode {
                RestartMode::Never => false,
                RestartMode::OnFailure => !status.success(),
                RestartMode::Always => true,
            };
            if wanted && agents[i].restarts < rule.max {
                agents[i].restarts += 1;
                warn!(agent = %id, %status, "died before the mission started: restarting it");
                journal.early_restarts.push(id);
                agents[i].respawn(spawner.agent(id, 0)?);
            } else {
                let why = format!(
                    "{id} died before the mission started ({status}){}",
                    if wanted {
                        " and has no restart left"
                    } else {
                        "; no restart policy covers it (see --restart)"
                    }
                );
                tell(to_world, &supervise::stop_line(&why));
                stopped = Some(why);
            }
        } else if !agents[i].joined && agents[i].restart_at.is_none() {
            warn!(agent = %id, %status, "a restarted agent died before it joined");
            inject::lost(id, tick, restart, agents);
        }
    }
    Ok(stopped)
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
