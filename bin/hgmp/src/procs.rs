//! `hgmp world`, `hgmp hunter`, `hgmp gatherer`, `hgmp generalist`: the processes of a
//! multi-process mission, which `hgmp run` starts for you (or start them by hand, each in its
//! own terminal, with the same `--mission`).

use crate::report_files::ReportFiles;
use crate::run::{ConfigArgs, start_recording};
use crate::{Failure, logging, summary};
use clap::Args;
use hgmp_ipc::agent::{AgentProcess, Behaviour, Exit};
use hgmp_ipc::supervise::BlockKind;
use hgmp_ipc::world::duties::{Reports, WorldDuties};
use hgmp_ipc::world::{WorldArgs, serve};
use hgmp_model::messages::{AgentId, Role};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args, Debug)]
pub struct WorldCmd {
    /// The mission's name: agents join it with the same `--mission`.
    #[arg(long)]
    pub mission: String,
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub files: ReportFiles,
    /// Print one machine-readable progress line per tick on standard output (for `hgmp run`).
    #[arg(long)]
    pub progress: bool,
    /// Write this process's log to DIR/world.log.
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// Started by a launcher (`hgmp run` passes it): read the launcher's lines on standard
    /// input (agents' processes that exited, stop) and end the mission when it closes (the
    /// launcher is gone: then --json, --csv and --digests are written); send ready, started,
    /// losses, rejoins and the reports on standard output instead of writing them.
    #[arg(long, hide = true)]
    pub launched: bool,
    /// With --launched: before every tick, wait for the launcher to inject the faults of that
    /// tick and restart agents.
    #[arg(long, hide = true)]
    pub supervised: bool,
    /// Also write the report as it is after T ticks to `PATH.tick-T` (with `--json PATH`;
    /// repeatable; for `hgmp scenario`'s checks at a tick).
    #[arg(long, value_name = "T", hide = true)]
    pub snapshot_at: Vec<u32>,
    #[command(flatten)]
    pub hosts: crate::hosts::WorldHosts,
}

#[derive(Args, Debug)]
pub struct AgentCmd {
    /// The mission to join (its world must be started with the same name).
    #[arg(long)]
    pub mission: String,
    /// The agent's index within its role, from 0.
    #[arg(long)]
    pub id: u32,
    /// How long to wait for the world to create the mission, in milliseconds.
    #[arg(long, default_value = "20000", value_name = "MS")]
    pub join_timeout_ms: u64,
    /// Write this process's log to DIR/<role>-<id>.log.
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// Fault: abort (SIGABRT) on receiving the observation of tick T (repeatable).
    #[arg(long, value_name = "T")]
    pub crash_at: Vec<u32>,
    /// Fault: answer nothing for N ticks from tick T, then carry on (repeatable).
    #[arg(long, value_name = "T:N", value_parser = parse_silence)]
    pub silence: Vec<(u32, u32)>,
    /// Started by `hgmp run`: the launcher says what went wrong with the mission, so a world
    /// that is gone ends this process quietly (exit code 1).
    #[arg(long, hide = true)]
    pub launched: bool,
    /// Test fixture: join, then never answer again.
    #[arg(long, hide = true)]
    pub hang_after_join: bool,
    /// Test fixture: join, then exit at once (as if killed right after the join).
    #[arg(long, hide = true)]
    pub exit_after_join: bool,
    /// Test fixture: do not leave on SIGTERM.
    #[arg(long, hide = true)]
    pub ignore_sigterm: bool,
    /// Fault (a gatherer): SIGKILL itself when a request comes after it answered N in one tick
    /// (an outside kill mid-negotiation, at a point a test names; docs/model.md, "Faults").
    #[arg(long, value_name = "N", hide = true)]
    pub crash_after_answers: Option<u32>,
    #[command(flatten)]
    pub hosts: crate::hosts::AgentHosts,
}

fn parse_silence(text: &str) -> Result<(u32, u32), String> {
    let (t, n) = text
        .split_once(':')
        .ok_or_else(|| format!("`{text}`: expected T:N (from tick T, N ticks)"))?;
    let t: u32 = t.parse().map_err(|_| format!("`{t}` is not a tick"))?;
    let n: u32 = n
        .parse()
        .map_err(|_| format!("`{n}` is not a number of ticks"))?;
    Ok((t, t.saturating_add(n)))
}

pub fn world(cmd: WorldCmd) -> Result<(), Failure> {
    let _span = logging::init("world", cmd.log_dir.as_deref(), cmd.launched)?;
    let launched = cmd.launched;
    // Under a launcher, what this process says names it (it shares the launcher's terminal).
    world_inner(cmd).map_err(|e| match e {
        Failure::Run(e) if launched => Failure::Run(e.context("the world process")),
        e => e,
    })
}

fn world_inner(cmd: WorldCmd) -> Result<(), Failure> {
    let launched = cmd.launched;
    // Check the config first, so that bad input is reported as such (exit code 2).
    let params = cmd.config.load()?;
    crate::outputs::check_outputs(
        &cmd.files
            .outputs(crate::outputs::Outputs::default())
            .input("the config file", cmd.config.path()),
    )?;
    let reports = match &cmd.files.json {
        _ if launched => Reports::Launcher,
        Some(json) => Reports::Files(json.clone()),
        None => Reports::Nowhere,
    };
    let recorder = match &cmd.files.record {
        Some(path) => Some(start_recording(path, &params, "ipc")?),
        None => None,
    };
    let env = hgmp_ipc::MissionEnv::new(&cmd.mission).map_err(|e| Failure::Input(e.to_string()))?;
    // Agents on other hosts: a Zenoh bridge, a process of its own (none without
    // --listen/--remote); it waits for this world's services.
    let logs = crate::hosts::Logs {
        dir: cmd.log_dir.as_deref(),
        name: "bridge-world".into(),
        launched,
    };
    let join = Duration::from_secs(30);
    let (bridge, remote) = crate::hosts::world_bridge(&cmd.mission, &cmd.hosts, join, &logs)?;
    let args = WorldArgs {
        mission: cmd.mission.clone(),
        config: cmd.config.path().map(std::path::Path::to_path_buf),
        overrides: cmd.config.all_overrides(),
        launched: cmd.launched,
        supervised: cmd.supervised,
        timings: cmd.files.timings.is_some(),
        remote,
    };
    let mut duties = WorldDuties::new(reports)
        .with_snapshots_at(cmd.snapshot_at.clone())
        .with_recorder(recorder)
        .with_live_feed(env)
        .with_pace(cmd.files.pace_ms.map(Duration::from_millis))
        .with_progress(cmd.progress.then(std::io::stdout));
    let served = serve(&args, |w| duties.tick(w));
    let out = match served {
        Ok(out) => {
            bridge.join()?;
            out
        }
        // The launcher stopped the mission before it began: it says why.
        Err(hgmp_ipc::IpcError::Stopped(why)) if launched && why.starts_with("stopped by") => {
            return Err(Failure::Quiet);
        }
        Err(
            e @ hgmp_ipc::IpcError::Shm(
                hgmp_shm::ShmError::MissionRunning { .. }
                | hgmp_shm::ShmError::RuntimeDir { .. }
                | hgmp_shm::ShmError::NotALock { .. },
            ),
        ) => {
            return Err(Failure::Input(e.to_string()));
        }
        Err(e) => return Err(Failure::Run(e.into())),
    };
    // Losses and missed deadlines were logged as they happened (a warning each), and are in the
    // report's `degraded` lines, which the exit message gives: nothing more to say here.
    let recorder = duties.finish();
    world_ending(&cmd, out, recorder)
}

/// After the last tick: the recording closed, the report handed to the launcher or written to
/// the user's files, the summary, and the exit that says how the mission went.
fn world_ending(
    cmd: &WorldCmd,
    out: hgmp_ipc::world::WorldOutcome,
    recorder: Option<hgmp_ipc::world::duties::FileRecorder>,
) -> Result<(), Failure> {
    let launched = cmd.launched;
    if let (Some(r), Some(path)) = (recorder, &cmd.files.record) {
        r.finish(&out.params, &out.report)
            .map_err(|e| Failure::Run(anyhow::anyhow!("writing {}: {e}", path.display())))?;
    }
    if launched && !out.launcher_gone {
        // The launcher writes the files (after adding what it saw of the faults).
        let json = hgmp_engine::output::to_json(&out.params, &out.report);
        if let Some(book) = &out.timings {
            hgmp_ipc::supervise::say_block(BlockKind::Timings, &book.to_json());
        }
        hgmp_ipc::supervise::say_block(BlockKind::Final, &json);
        hgmp_ipc::supervise::say_block(BlockKind::Digests, &out.digests);
    } else {
        // By hand, or the launcher is gone: the files the user asked for.
        cmd.files.write(&out.params, &out.report, &out.digests)?;
    }
    if !cmd.progress {
        crate::outputs::say(
            &summary::render(&out.params, &out.report),
            cmd.files.to_stdout(),
        );
    }
    if let (Some(path), Some(book)) = (&cmd.files.timings, &out.timings)
        && (!launched || out.launcher_gone)
    {
        crate::timings::write(path, book)?;
    }
    match out.failure {
        None if out.report.degraded.is_empty() => Ok(()),
        // A launcher says it itself (with what it adds of the faults).
        None if launched => Ok(()),
        None => Err(Failure::Degraded(summary::degraded_message(&out.report))),
        // Interrupted or failed: the launcher says it, once, for the whole mission.
        Some(_) if launched => Err(Failure::Quiet),
        Some(e) => Err(Failure::Run(anyhow::anyhow!(
            "{e} (the report of the {} ticks run is marked incomplete)",
            out.report.mission.ticks
        ))),
    }
}

pub fn agent(
    role: Role,
    cmd: AgentCmd,
    registry: &hgmp_engine::alloc::Registry,
) -> Result<(), Failure> {
    let me = AgentId {
        role,
        index: cmd.id,
    };
    let _span = logging::init(
        &format!("{}-{}", role.name(), cmd.id),
        cmd.log_dir.as_deref(),
        cmd.launched,
    )?;
    // What an agent process says names it: several share a terminal.
    agent_inner(me, cmd, registry).map_err(|e| match e {
        Failure::Run(e) => Failure::Run(e.context(me.to_string())),
        Failure::Input(m) => Failure::Input(format!("{me}: {m}")),
        e => e,
    })
}

fn agent_inner(
    me: AgentId,
    cmd: AgentCmd,
    registry: &hgmp_engine::alloc::Registry,
) -> Result<(), Failure> {
    let behaviour = Behaviour {
        crash_at: cmd.crash_at.clone(),
        silence: cmd.silence.clone(),
        hang_after_join: cmd.hang_after_join,
        exit_after_join: cmd.exit_after_join,
        ignore_sigterm: cmd.ignore_sigterm,
        crash_after_answers: cmd.crash_after_answers,
    };
    // A launcher that is gone cannot say what went wrong, nor collect this process: leave.
    if cmd.launched && !hgmp_ipc::launch::tie_to_launcher() {
        tracing::info!("the launcher is gone already: leaving");
        return Err(Failure::Quiet);
    }
    let quiet = |e: hgmp_ipc::IpcError| match e {
        hgmp_ipc::IpcError::WorldGone(_) if cmd.launched => {
            tracing::info!("{e}");
            Failure::Quiet
        }
        e @ hgmp_ipc::IpcError::SlotTaken { .. } => Failure::Input(e.to_string()),
        hgmp_ipc::IpcError::Shm(hgmp_shm::ShmError::Interrupted) => stopped(cmd.launched),
        e => Failure::Run(e.into()),
    };
    let join_timeout = Duration::from_millis(cmd.join_timeout_ms);
    // The world on another host: this process also starts this host's Zenoh bridge.
    let logs = crate::hosts::Logs {
        dir: cmd.log_dir.as_deref(),
        name: format!("bridge-{}-{}", me.role.name(), me.index),
        launched: cmd.launched,
    };
    let bridge = crate::hosts::agent_bridge(&cmd.mission, me, &cmd.hosts, join_timeout, &logs)?;
    let proc = match AgentProcess::join_with(&cmd.mission, me, join_timeout, registry) {
        Ok(p) => p.with_behaviour(behaviour),
        Err(e) => return Err(bridge.failed().unwrap_or_else(|| quiet(e))),
    };
    let ran = proc.run().map_err(quiet);
    bridge.finish()?;
    match ran? {
        Exit::Finished => Ok(()),
        // The world says why; a launcher says it to the user.
        Exit::Aborted if cmd.launched => Err(Failure::Quiet),
        Exit::Aborted => Err(Failure::Run(anyhow::anyhow!(
            "the world ended the mission early: leaving"
        ))),
        Exit::Terminated => Err(stopped(cmd.launched)),
    }
}

/// An agent ended by SIGINT or SIGTERM: a failure (exit code 1), which a launcher's restart
/// policy `on-failure` restarts. Ctrl-C reaches every process of the terminal's group: the
/// launcher says it once.
fn stopped(launched: bool) -> Failure {
    if launched {
        Failure::Quiet
    } else {
        Failure::Run(anyhow::anyhow!("stopped by a signal"))
    }
}

/// How many live processes have `word` (a mission name) in their command line.
pub fn processes_naming(word: &str) -> usize {
    let Ok(rd) = std::fs::read_dir("/proc") else {
        return 0;
    };
    rd.filter_map(|e| e.ok())
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .bytes()
                .all(|b| b.is_ascii_digit())
        })
        .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
        .filter(|cmd| cmd.split(|&b| b == 0).any(|arg| arg == word.as_bytes()))
        .count()
}
