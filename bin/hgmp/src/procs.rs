//! `hgmp world`, `hgmp hunter`, `hgmp gatherer`, `hgmp generalist`: the processes of a
//! multi-process mission, which `hgmp run` starts for you (or start them by hand, each in its
//! own terminal, with the same `--mission`).

use crate::run::{ConfigArgs, start_recording, write_outputs};
use crate::{Failure, logging, summary};
use clap::Args;
use hgmp_ipc::agent::{AgentProcess, Behaviour, Exit};
use hgmp_ipc::launch::{Progress, partial_path, snapshot_path};
use hgmp_ipc::world::{WorldArgs, serve};
use hgmp_model::messages::{AgentId, Role};
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct WorldCmd {
    /// The mission's name: agents join it with the same `--mission`.
    #[arg(long)]
    pub mission: String,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Write the full report as JSON to this file.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write one CSV row per agent to this file.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write the world's digest after every tick to this file.
    #[arg(long, value_name = "PATH")]
    pub digests: Option<PathBuf>,
    /// Write a recording of the mission to this file (see `hgmp run --record`).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Make each tick last at least this many milliseconds (for watching; results unchanged).
    #[arg(long, value_name = "MS", value_parser = clap::value_parser!(u64).range(0..=5000))]
    pub pace_ms: Option<u64>,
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

/// Ticks between two snapshots of the report (`--json PATH` also writes `PATH.partial`), so
/// that a world killed mid-mission leaves what it measured.
const SNAPSHOT_EVERY: u32 = 50;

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
    let args = WorldArgs {
        mission: cmd.mission.clone(),
        config: cmd.config.path().map(std::path::Path::to_path_buf),
        overrides: cmd.config.all_overrides(),
        launched: cmd.launched,
        supervised: cmd.supervised,
    };
    let launched = cmd.launched;
    // Check the config first, so that bad input is reported as such (exit code 2).
    let params = cmd.config.load()?;
    crate::outputs::check_outputs(
        &crate::outputs::Outputs::default()
            .file("--json", cmd.json.as_deref())
            .file("--csv", cmd.csv.as_deref())
            .file("--digests", cmd.digests.as_deref())
            .file("--record", cmd.record.as_deref())
            .input("the config file", cmd.config.path()),
    )?;
    let progress = cmd.progress;
    let partial = cmd.json.as_ref().map(|p| partial_path(p));
    let mut recorder = match &cmd.record {
        Some(path) => Some(start_recording(path, &params, "ipc")?),
        None => None,
    };
    let env = hgmp_ipc::MissionEnv::new(&cmd.mission).map_err(|e| Failure::Input(e.to_string()))?;
    // Agents on other hosts: a Zenoh bridge on a thread (none without --listen/--remote).
    let bridge = crate::hosts::world_bridge(&cmd.mission, &cmd.hosts, Duration::from_secs(30))?;
    let mut live = Live::default();
    let pace = cmd.pace_ms.map(Duration::from_millis);
    let mut tick_start = Instant::now();
    let served = serve(&args, |w| {
        if w.tick() % SNAPSHOT_EVERY == 0 && (launched || partial.is_some()) {
            let mut r = w.report();
            r.complete = false;
            let text = hgmp_engine::output::to_json(w.params(), &r);
            match &partial {
                _ if launched => hgmp_ipc::supervise::say_block("partial", &text),
                Some(path) => write_atomically(path, &text),
                None => {}
            }
        }
        if cmd.snapshot_at.contains(&w.tick()) && (launched || cmd.json.is_some()) {
            let mut r = w.report();
            r.complete = w.finished();
            let text = hgmp_engine::output::to_json(w.params(), &r);
            match &cmd.json {
                _ if launched => {
                    hgmp_ipc::supervise::say_block(&format!("tick-{}", w.tick()), &text)
                }
                Some(json) => write_atomically(&snapshot_path(json, w.tick()), &text),
                None => {}
            }
        }
        if let Some(r) = &mut recorder {
            r.tick(w);
        }
        live.tick(&env, w);
        if let Some(pace) = pace {
            let end = tick_start + pace;
            let now = Instant::now();
            if now < end {
                std::thread::sleep(end - now);
            }
            tick_start = Instant::now();
        }
        // At most ~100 lines per mission: the launcher wakes for each one.
        let every = (w.params().iterations / 100).max(1);
        if progress && (w.tick() % every == 0 || w.tick() == w.params().iterations) {
            let m = w.report();
            let p = Progress {
                tick: w.tick(),
                iterations: w.params().iterations,
                gathered: m.mission.gathered,
                eta_t: m.mission.eta_t,
            };
            // The launcher may be gone: a closed pipe must not end the mission.
            use std::io::Write;
            let _ = writeln!(std::io::stdout(), "{}", p.line());
        }
    });
    let out = match served {
        Ok(out) => {
            bridge.join()?;
            out
        }
        // The launcher stopped the mission before it began: it says why.
        Err(hgmp_ipc::IpcError::Stopped(why)) if launched && why.starts_with("stopped by") => {
            return Err(Failure::Quiet);
        }
        Err(e @ hgmp_ipc::IpcError::MissionRunning { .. }) => {
            return Err(Failure::Input(e.to_string()));
        }
        Err(e) => return Err(Failure::Run(e.into())),
    };
    // Losses and missed deadlines were logged as they happened (a warning each), and are in the
    // report's `degraded` lines, which the exit message gives: nothing more to say here.
    if let (Some(r), Some(path)) = (recorder, &cmd.record) {
        r.finish(&out.params, &out.report)
            .map_err(|e| Failure::Run(anyhow::anyhow!("writing {}: {e}", path.display())))?;
    }
    if launched && !out.launcher_gone {
        // The launcher writes the files (after adding what it saw of the faults).
        let json = hgmp_engine::output::to_json(&out.params, &out.report);
        hgmp_ipc::supervise::say_block("final", &json);
        hgmp_ipc::supervise::say_block("digests", &out.digests);
    } else {
        // By hand, or the launcher is gone: the files the user asked for.
        write_outputs(
            &out.params,
            &out.report,
            cmd.json.as_deref(),
            cmd.csv.as_deref(),
        )?;
        if let Some(path) = &cmd.digests {
            std::fs::write(path, &out.digests).map_err(|e| Failure::Run(e.into()))?;
        }
    }
    if let Some(p) = &partial {
        let _ = std::fs::remove_file(p);
    }
    if !progress {
        crate::say_out(&summary::render(&out.params, &out.report));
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

/// Write `text` to `path` through a temporary file and a rename: a reader never sees half.
fn write_atomically(path: &std::path::Path, text: &str) {
    let tmp = partial_path(&partial_path(path));
    if std::fs::write(&tmp, text).is_ok() {
        let _ = std::fs::rename(&tmp, path);
    }
}

/// The world's live feed for `hgmp watch`, made at the first tick (the mission's directory
/// exists by then) and dropped after the last, before the world cleans the mission up. A feed
/// that cannot be made is a warning: watching is never worth failing a mission for.
#[derive(Default)]
struct Live {
    feed: Option<hgmp_ipc::live::LiveFeed>,
    failed: bool,
}

impl Live {
    fn tick(&mut self, env: &hgmp_ipc::MissionEnv, w: &hgmp_model::world::World) {
        if self.feed.is_none() && !self.failed && !w.finished() {
            match hgmp_ipc::live::LiveFeed::create(env) {
                Ok(f) => self.feed = Some(f),
                Err(e) => {
                    tracing::warn!("no live feed for watchers: {e}");
                    self.failed = true;
                }
            }
        }
        let Some(feed) = &mut self.feed else { return };
        if feed.summary_watched() {
            let m = w.report().mission;
            let agents: Vec<_> = w.agents().collect();
            let summary = hgmp_ipc::live::LiveSummary {
                tick: w.tick(),
                iterations: w.params().iterations,
                gathered: m.gathered,
                agents: agents.len() as u32,
                agents_alive: agents
                    .iter()
                    .filter(|a| w.alive(**a).unwrap_or(false))
                    .count() as u32,
                finished: u32::from(w.finished()),
                board: w.board().len() as u32,
                eta_t: m.eta_t,
                ..Default::default()
            };
            let _ = feed.publish_summary(summary);
        }
        if feed.watched() {
            let bytes = hgmp_record::encode_frame(&hgmp_record::capture::frame(w));
            let _ = feed.publish(&bytes);
            if w.finished() {
                // An empty frame: the mission is over, watchers let go of it.
                let _ = feed.publish(&[]);
            }
        }
        if w.finished() {
            self.feed = None;
        }
    }
}

pub fn agent(role: Role, cmd: AgentCmd) -> Result<(), Failure> {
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
    agent_inner(me, cmd).map_err(|e| match e {
        Failure::Run(e) => Failure::Run(e.context(me.to_string())),
        Failure::Input(m) => Failure::Input(format!("{me}: {m}")),
        e => e,
    })
}

fn agent_inner(me: AgentId, cmd: AgentCmd) -> Result<(), Failure> {
    let behaviour = Behaviour {
        crash_at: cmd.crash_at.clone(),
        silence: cmd.silence.clone(),
        hang_after_join: cmd.hang_after_join,
        exit_after_join: cmd.exit_after_join,
        ignore_sigterm: cmd.ignore_sigterm,
    };
    let quiet = |e: hgmp_ipc::IpcError| match e {
        hgmp_ipc::IpcError::WorldGone(_) if cmd.launched => {
            tracing::info!("{e}");
            Failure::Quiet
        }
        e => Failure::Run(e.into()),
    };
    let join_timeout = Duration::from_millis(cmd.join_timeout_ms);
    // The world on another host: this process also runs this host's Zenoh bridge.
    let bridge = crate::hosts::agent_bridge(&cmd.mission, me, &cmd.hosts, join_timeout)?;
    let proc = match AgentProcess::join(&cmd.mission, me, join_timeout) {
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
        // Ctrl-C reaches every process of the terminal's group: the launcher says it once.
        Exit::Terminated if cmd.launched => Ok(()),
        Exit::Terminated => {
            eprintln!("{me}: stopped by a signal");
            Ok(())
        }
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
