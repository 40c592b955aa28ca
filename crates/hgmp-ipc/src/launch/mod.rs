//! The launcher behind `hgmp run`: starts the world server and one process per agent from the
//! same executable, follows the world's progress, collects its report, and makes sure nothing is
//! left: no child process, no shared-memory file, no runtime directory of the mission.
//!
//! - `book.rs`: the launcher's state machine (events in, actions out), sans-IO, with
//!   `slot.rs` (one agent's slot and its restart rule) and `journal.rs` (the faults it played
//!   and the losses it heard, and how they go into the report).
//! - this file: the launch, and the short loop that feeds the book and carries out its actions.
//! - `procs.rs`: the agent processes (start, signal, kill, look); `children.rs`: the guards,
//!   the interrupts and the commands; `pipe.rs`: the world's output; `reports.rs`: its blocks
//!   and the mission's result.

use crate::error::IpcError;
use hgmp_model::fault_plan::FaultPlan;
use hgmp_model::faults::FaultSpec;
use hgmp_model::messages::AgentId;
use hgmp_shm::{MissionEnv, runtime_root};
use std::path::PathBuf;
use std::process::ExitStatus;
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

mod book;
mod children;
mod events;
mod journal;
mod pipe;
mod procs;
mod reports;
mod slot;

pub use crate::supervise::Progress;
use book::{Action, Event, Launcher};
pub use children::tie_to_launcher;
use children::{Children, Cleanup, Spawner, WORLDS, forward_interrupts, world_command};
use pipe::{FromWorld, WATCH, read_world, tell};
use procs::Agents;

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
    /// Agents that this launcher does not start: they join from other hosts (`hgmp run
    /// --remote`) or are started by hand (`--external`).
    pub remote: Vec<AgentId>,
    /// `--timings`: the launcher's own book (its `launch` and `spawned` marks), off by default.
    pub timings: crate::timings::Timings,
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
/// agents by their rule (see `supervise` and `book`). The world's reports come over its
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
    // files go: its children are killed first (`Children`, `Agents`), then this cleans up.
    let mut cleanup = Cleanup::new(&env);
    let plan = Plan::new(args)?;
    let spawner = Spawner {
        args,
        mission: &name,
    };
    let mut book = Launcher::new(
        plan.local.clone(),
        plan.faults,
        plan.mission.restart.clone(),
        !args.remote.is_empty(),
    );
    let ran = run_world(args, &spawner, &mut book, &mut on_progress);
    // The mission's files are this launch's if its world had the name (it said ready);
    // otherwise (refused: another world has it) they may be another launch's.
    let leftovers = cleanup.now(book.world_was_ready());
    let status = ran?;
    if args.timings.is_on() {
        for (name, ns) in book.journal().timings() {
            args.timings.record(&name, ns);
        }
    }
    let got = book.finish(&plan.mission.params, &name, status)?;
    Ok(Launched {
        mission: name,
        report_json: got.report_json,
        digests: got.digests,
        leftovers,
        snapshots: got.snapshots,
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

/// The mission as configured, the agents this launcher starts and their faults.
struct Plan {
    mission: hgmp_config::Mission,
    /// The agents this launcher starts (and plays faults on): not those of other hosts.
    local: Vec<AgentId>,
    /// The fault plan, the same the in-process engine plays.
    faults: FaultPlan,
}

impl Plan {
    fn new(args: &LaunchArgs) -> Result<Plan, IpcError> {
        let mut mission = match &args.config {
            Some(p) => hgmp_config::load_mission(p, &args.overrides)?,
            None => hgmp_config::parse_mission("", std::path::Path::new("."), &args.overrides)?,
        };
        if let Some(policy) = &args.restart {
            mission.restart.default.mode = hgmp_config::faults::RestartMode::from_name(policy)
                .ok_or_else(|| IpcError::RestartPolicy(policy.clone()))?;
        }
        let team = mission.params.agents();
        let local: Vec<AgentId> = team
            .iter()
            .copied()
            .filter(|a| !args.remote.contains(a))
            .collect();
        crate::preflight::check(
            team.len() as u64,
            mission.params.memory_estimate().processes(),
        )?;
        let faults = hgmp_config::faults::plan(&mission, &args.faults, &local);
        Ok(Plan {
            mission,
            local,
            faults,
        })
    }
}

/// Start the world, feed the book what it says and what the agent processes do until its
/// output ends, then let every process finish. The world's exit status.
fn run_world(
    args: &LaunchArgs,
    spawner: &Spawner<'_>,
    book: &mut Launcher,
    on_progress: &mut impl FnMut(Progress),
) -> Result<ExitStatus, IpcError> {
    let mut world = world_command(args, spawner.mission, book.supervised())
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
    let mut agents = Agents::new(spawner);
    loop {
        let event = match rx.recv_timeout(WATCH) {
            Ok(FromWorld::Line(line)) => Event::heard(line, |a| agents.exit_status(a)),
            Ok(FromWorld::Block(kind, text)) => Some(Event::Block(kind, text)),
            Ok(FromWorld::End) | Err(RecvTimeoutError::Disconnected) => break,
            Err(RecvTimeoutError::Timeout) => Some(Event::Timer),
        };
        let Some(event) = event else { continue };
        book.handle(event, Instant::now());
        while let Some(action) = book.poll_action() {
            let answer = carry_out(
                action,
                &mut agents,
                &mut to_world,
                on_progress,
                &args.timings,
            )?;
            if let Some(answer) = answer {
                book.handle(answer, Instant::now());
            }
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
    agents.resume(&book.stopped_agents());
    children.0.extend(agents.into_children());
    // The world told the agents to finish; give them a moment, then make sure. After a
    // failed world, agents that never joined wait for nothing: a short moment only.
    let grace = if status.success() { 5000 } else { 500 };
    children.finish(Duration::from_millis(grace));
    Ok(status)
}

/// Do what the book asked; the answer it waits for, if any.
fn carry_out(
    action: Action,
    agents: &mut Agents<'_>,
    to_world: &mut Option<std::process::ChildStdin>,
    on_progress: &mut impl FnMut(Progress),
    timings: &crate::timings::Timings,
) -> Result<Option<Event>, IpcError> {
    match action {
        Action::Spawn { agent, plays, .. } => agents.spawn(agent, &plays)?,
        Action::Play { agent, signal } => {
            return Ok(Some(Event::Played(agents.play(agent, signal))));
        }
        Action::Kill(agent) => agents.kill(agent),
        Action::Look => return Ok(Some(Event::Looked(agents.look()))),
        Action::Tell(line) => tell(to_world, &line),
        Action::Progress(p) => on_progress(p),
        Action::Mark(what) => timings.mark(what),
    }
    Ok(None)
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
