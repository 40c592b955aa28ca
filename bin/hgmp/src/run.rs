//! `hgmp run` and `hgmp validate`.

use crate::memory::MemoryArgs;
use crate::outputs::{Outputs, check_outputs};
use crate::report_files::ReportFiles;
use crate::{Failure, summary};
use anyhow::Context;
use clap::{Args, ValueEnum};
use hgmp_ipc::timings::Timings;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use std::path::{Path, PathBuf};

/// How agents are run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TransportKind {
    /// A world-server process and one OS process per agent, over iceoryx2 shared memory.
    Ipc,
    /// Every agent's state machine in this process (deterministic reference, fastest).
    Inproc,
}

/// Where the mission comes from: a config file and overrides.
#[derive(Args, Debug, Clone)]
pub struct ConfigArgs {
    /// Mission config (TOML); keys are documented in config/README.md. Without it, the paper's
    /// defaults.
    #[arg(long, short)]
    pub config: Option<PathBuf>,
    /// The mission config as a positional argument: `hgmp run config/paper.toml` is
    /// `hgmp run --config config/paper.toml`.
    #[arg(value_name = "CONFIG", conflicts_with = "config")]
    pub config_file: Option<PathBuf>,
    /// Override a config key, e.g. `--set gatherer.queue=10` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// The mission seed, 0 to 9223372036854775807 (overrides `mission.seed`).
    #[arg(long, value_parser = parse_seed, allow_negative_numbers = true)]
    pub seed: Option<u64>,
}

/// A seed: an integer from 0 to `i64::MAX` (what a config's `mission.seed` can hold).
fn parse_seed(text: &str) -> Result<u64, String> {
    let range = format!("seeds are non-negative integers, from 0 to {}", i64::MAX);
    match text.trim().parse::<i128>() {
        Ok(n) if (0..=i128::from(i64::MAX)).contains(&n) => Ok(n as u64),
        Ok(n) if n < 0 => Err(format!("negative: {range}")),
        Ok(_) => Err(format!("too large: {range}")),
        Err(_) => Err(format!("not an integer: {range}")),
    }
}

impl ConfigArgs {
    /// The config file, given as `--config FILE` or as the positional `FILE`.
    pub fn path(&self) -> Option<&Path> {
        self.config.as_deref().or(self.config_file.as_deref())
    }

    /// The overrides, with `--seed` last.
    pub fn all_overrides(&self) -> Vec<String> {
        let mut overrides = self.overrides.clone();
        if let Some(seed) = self.seed {
            overrides.push(format!("mission.seed={seed}"));
        }
        overrides
    }

    pub fn load(&self) -> Result<Params, Failure> {
        self.load_mission().map(|m| m.params)
    }

    /// The whole config (parameters, runtime settings, faults and restarts), validated but not
    /// built: nothing of the mission's size is allocated yet.
    pub fn parse(&self) -> Result<hgmp_config::Mission, Failure> {
        let overrides = self.all_overrides();
        let parsed = match self.path() {
            Some(path) => hgmp_config::load_mission(path, &overrides),
            None => hgmp_config::parse_mission("", Path::new("."), &overrides),
        };
        parsed.map_err(|e| Failure::Input(e.to_string()))
    }

    /// As [`ConfigArgs::parse`], and the world built once to check what only a built grid can
    /// tell (enough free tiles).
    pub fn load_mission(&self) -> Result<hgmp_config::Mission, Failure> {
        let mission = self.parse()?;
        check_world(&mission.params)?;
        Ok(mission)
    }
}

/// Build the world of `params` once: what only a built grid can tell (enough free tiles).
fn check_world(params: &Params) -> Result<(), Failure> {
    hgmp_model::world::World::new(params)
        .map(|_| ())
        .map_err(|e| Failure::Input(e.to_string()))
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// How agents run: `ipc` starts a world process and one process per agent.
    #[arg(long, value_enum, default_value = "ipc")]
    pub transport: TransportKind,
    /// The mission's name (ipc): every service lives under it. Default: a unique name.
    #[arg(long)]
    pub mission: Option<String>,
    #[command(flatten)]
    pub files: ReportFiles,
    /// Write one log file per process to this directory (ipc).
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// Inject a fault (repeatable), as a `[[faults]]` entry in one line: KIND TARGET and
    /// key=value words, e.g. "kill gatherer:1 at=200", "stop gatherer:0 at=100 duration=100",
    /// "kill random every=50", "crash hunter rate=0.01". KIND: kill, stop, continue, crash,
    /// silence, rejoin; TARGET: ROLE:INDEX, a role, or random. Played at the same ticks, with
    /// the same effects, in-process and as processes.
    #[arg(long = "fault", value_name = "FAULT")]
    pub faults: Vec<String>,
    /// Restart lost agents: never, on-failure or always; overrides `[restart] policy`.
    #[arg(long, value_name = "POLICY", value_parser = ["never", "on-failure", "always"])]
    pub restart: Option<String>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// Agents on other hosts (ipc): `--listen tcp/0.0.0.0:7447 --remote gatherer:1` starts
    /// the world with them and only the local agents, and waits for the named ones to join.
    #[command(flatten)]
    pub hosts: crate::hosts::WorldHosts,
    /// Agents this launcher does not start (ipc; `gatherer:1,hunter:3`): started by hand on
    /// this host (`hgmp gatherer --mission NAME --id 1`, or `python -m hgmp.agent ...`), they
    /// join as agents the launcher starts do, within `runtime.join_timeout_ms` of the last
    /// join. Needs --mission.
    #[arg(long, value_name = "AGENTS")]
    pub external: Option<String>,
}

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// The config file to check.
    pub config: PathBuf,
    /// Override a config key (repeatable), checked like the file.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// How the mission would run, for its memory estimate (see `hgmp run --transport`).
    #[arg(long, value_enum, default_value = "ipc")]
    pub transport: TransportKind,
    #[command(flatten)]
    pub memory: MemoryArgs,
}

pub fn run(args: RunArgs, registry: &hgmp_engine::alloc::Registry) -> Result<(), Failure> {
    let timings = Timings::new(args.files.timings.is_some());
    timings.mark("launch");
    let mission = args.config.parse()?;
    let params = mission.params.clone();
    if let Some(name) = &args.mission {
        hgmp_ipc::MissionEnv::new(name).map_err(|e| Failure::Input(format!("--mission: {e}")))?;
    }
    let faults = args
        .faults
        .iter()
        .map(|f| {
            hgmp_config::faults::parse_fault_for(f, &params)
                .map_err(|e| Failure::Input(e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut remote = args
        .hosts
        .remote_agents(&params, &faults, &mission.faults)?;
    if args.transport == TransportKind::Inproc && args.hosts.wanted() {
        return Err(Failure::Input(
            "--listen, --remote and --zenoh-config start agents on other hosts: they need --transport ipc"
                .into(),
        ));
    }
    remote.extend(external_agents(
        &args,
        &params,
        &faults,
        &mission.faults,
        &remote,
    )?);
    check_outputs(
        &args
            .files
            .outputs(Outputs::default())
            .dir("--log-dir", args.log_dir.as_deref())
            .input("the config file", args.config.path()),
    )?;
    args.memory
        .budget()
        .check_mission(&params, args.transport == TransportKind::Ipc)?;
    check_world(&params)?;
    // A user's allocator must be one this executable registered (its agents are this too).
    registry
        .check(&params)
        .map_err(|e| Failure::Input(format!("allocator: {e}")))?;
    let mut world_failed = None;
    let (report, digests, book) = match args.transport {
        TransportKind::Inproc => {
            let (report, digests, book) =
                run_inproc(&args, mission, &params, &faults, registry, &timings)?;
            (report, digests, Some(book))
        }
        TransportKind::Ipc => {
            let (report, launched) = run_ipc(&args, &params, faults, remote, timings)?;
            world_failed = launched.world_failed;
            (report, launched.digests, launched.timings)
        }
    };
    args.files.write(&params, &report, &digests)?;
    if !args.quiet {
        crate::outputs::say(&summary::render(&params, &report), args.files.to_stdout());
    }
    if let (Some(path), Some(book)) = (&args.files.timings, &book) {
        crate::timings::write(path, book)?;
    }
    if !report.complete {
        return Err(Failure::Run(anyhow::anyhow!(
            "{}",
            interrupted(&report, params.iterations, world_failed.as_deref())
        )));
    }
    if !report.degraded.is_empty() {
        return Err(Failure::Degraded(summary::degraded_message(&report)));
    }
    Ok(())
}

/// The mission in-process: its report, its digests (when asked for) and the timings book; the
/// recording written as it goes.
fn run_inproc(
    args: &RunArgs,
    mission: hgmp_config::Mission,
    params: &Params,
    faults: &[hgmp_model::faults::FaultSpec],
    registry: &hgmp_engine::alloc::Registry,
    timings: &Timings,
) -> Result<(Report, String, hgmp_ipc::timings::Book), Failure> {
    let mut digests = String::new();
    let mut recorder = match &args.files.record {
        Some(path) => Some(start_recording(path, params, "inproc")?),
        None => None,
    };
    let mut last = None;
    let want_digests = args.files.digests.is_some();
    let on_tick = |w: &hgmp_model::world::World| {
        timings.tick_done(&mut last);
        // The digest hashes every task each tick (~10% of a paper mission): only
        // when asked for.
        if want_digests {
            digests.push_str(&hgmp_engine::digest_line(w));
        }
        if let Some(r) = &mut recorder {
            r.tick(w);
        }
    };
    let plan = inproc_plan(mission, faults, args.restart.as_deref())?;
    let report = match plan {
        Some(plan) => hgmp_engine::run_inproc_faulted_in(params, registry, plan, on_tick),
        None => hgmp_engine::run_inproc_observed_in(params, registry, on_tick),
    }
    .map_err(|e| Failure::Input(e.to_string()))?;
    if let (Some(r), Some(path)) = (recorder, &args.files.record) {
        r.finish(params, &report)
            .with_context(|| format!("writing the recording {}", path.display()))?;
    }
    if let Some(at) = last {
        timings.mark_at("last_tick", at);
    }
    Ok((report, digests, timings.take()))
}

/// The fault plan an in-process mission plays (the config's `[[faults]]` and `[restart]`,
/// `--fault`, `--restart`), the same as the launcher's of a mission as processes; none when
/// nothing is planned.
fn inproc_plan(
    mut mission: hgmp_config::Mission,
    faults: &[hgmp_model::faults::FaultSpec],
    restart: Option<&str>,
) -> Result<Option<hgmp_model::fault_plan::FaultPlan>, Failure> {
    if let Some(policy) = restart {
        mission.restart.default.mode = hgmp_config::faults::RestartMode::from_name(policy)
            .ok_or_else(|| Failure::Input(format!("--restart {policy}: not a policy")))?;
    }
    let team = mission.params.agents();
    let plan = hgmp_config::faults::plan(&mission, faults, &team);
    Ok((!plan.is_empty()).then_some(plan))
}

/// The agents of `--external`, checked: processes of the mission's agents (a fault cannot
/// target one: the launcher has no process of it to signal), not also `--remote`, under a
/// mission name the user knows.
fn external_agents(
    args: &RunArgs,
    params: &Params,
    faults: &[hgmp_model::faults::FaultSpec],
    config_faults: &[hgmp_model::faults::FaultSpec],
    remote: &[hgmp_model::messages::AgentId],
) -> Result<Vec<hgmp_model::messages::AgentId>, Failure> {
    let Some(text) = &args.external else {
        return Ok(Vec::new());
    };
    if args.transport == TransportKind::Inproc {
        return Err(Failure::Input(
            "--external names agent processes started by hand: it needs --transport ipc".into(),
        ));
    }
    if args.mission.is_none() {
        return Err(Failure::Input(
            "--external needs --mission NAME: the agents started by hand join the mission by its name"
                .into(),
        ));
    }
    let why = "is started by hand (--external): the launcher has no process of it to signal";
    let external =
        crate::hosts::named_agents("--external", text, params, faults, config_faults, why)?;
    if let Some(a) = external.iter().find(|a| remote.contains(a)) {
        return Err(Failure::Input(format!(
            "--external {a}: it is --remote too (an agent joins from one place)"
        )));
    }
    Ok(external)
}

/// One line for a mission that stopped before its end: why, after how many ticks. `world_failed`
/// is the world process's exit status if it failed (`signal: 9 (SIGKILL)` names a kill).
pub fn interrupted(report: &Report, iterations: u32, world_failed: Option<&str>) -> String {
    let ticks = report.mission.ticks;
    // The world's first `degraded` line says why it stopped: "stopped after N ticks: WHY".
    let said = report.degraded.first().map(|d| {
        d.strip_prefix(&format!("stopped after {ticks} ticks: "))
            .unwrap_or(d)
            .to_string()
    });
    let why = match (world_failed, said) {
        (Some(status), _) if status.contains("signal") => {
            format!("the world process was killed ({status})")
        }
        (_, Some(said)) => said,
        (Some(status), None) => format!("the world process failed ({status})"),
        (None, None) => "the mission was interrupted".to_string(),
    };
    format!("{why} after {ticks} of {iterations} ticks; the report is marked incomplete")
}

fn run_ipc(
    args: &RunArgs,
    params: &Params,
    faults: Vec<hgmp_model::faults::FaultSpec>,
    remote: Vec<hgmp_model::messages::AgentId>,
    timings: Timings,
) -> Result<(Report, hgmp_ipc::launch::Launched), Failure> {
    // The launcher's own log (faults played, restarts): with --log-dir, or when RUST_LOG asks.
    let _span = if args.log_dir.is_some() || std::env::var_os("RUST_LOG").is_some() {
        Some(crate::logging::init(
            "launcher",
            args.log_dir.as_deref(),
            false,
        )?)
    } else {
        None
    };
    let exe = std::env::current_exe().context("finding the hgmp executable")?;
    let launch = hgmp_ipc::launch::LaunchArgs {
        exe,
        mission: args.mission.clone(),
        config: args.config.path().map(Path::to_path_buf),
        overrides: args.config.all_overrides(),
        log_dir: args.log_dir.clone(),
        faults,
        restart: args.restart.clone(),
        snapshots: Vec::new(),
        world_args: [args.files.world_args(), args.hosts.world_args()].concat(),
        remote,
        timings,
    };
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(params.iterations as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} tick {pos}/{len} [{bar:30}] {msg} ({elapsed})",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        bar
    };
    let launched = hgmp_ipc::launch::launch(&launch, |p| {
        bar.set_position(p.tick as u64);
        bar.set_message(format!("gathered {} eta_t {:.4}", p.gathered, p.eta_t));
    })
    .map_err(|e| match e {
        e @ (hgmp_ipc::IpcError::Shm(
            hgmp_shm::ShmError::MissionRunning { .. }
            | hgmp_shm::ShmError::RuntimeDir { .. }
            | hgmp_shm::ShmError::NotALock { .. },
        )
        | hgmp_ipc::IpcError::TooLarge { .. }) => Failure::Input(e.to_string()),
        // Its world said why (a name taken a moment ago, say): exit code 2 with that.
        hgmp_ipc::IpcError::WorldRefused { .. } => Failure::QuietInput,
        e => Failure::Run(e.into()),
    })?;
    bar.finish_and_clear();
    if !launched.leftovers.is_empty() {
        crate::say_err(format_args!(
            "warning: mission {} left {:?}",
            launched.mission, launched.leftovers
        ));
    }
    let report = hgmp_engine::output::from_json(&launched.report_json)
        .context("reading the world's report")?;
    Ok((report, launched))
}

/// A recorder writing to `path`, its header already written.
pub fn start_recording(
    path: &Path,
    params: &Params,
    transport: &str,
) -> Result<hgmp_record::capture::Recorder<std::io::BufWriter<std::fs::File>>, Failure> {
    let header = hgmp_record::capture::header(params, params.agents(), transport);
    let writer = hgmp_record::Writer::create(path, &header)
        .with_context(|| format!("starting the recording {}", path.display()))?;
    Ok(hgmp_record::capture::Recorder::new(writer))
}

pub fn validate(args: ValidateArgs) -> Result<(), Failure> {
    let params = hgmp_config::load(&args.config, &args.overrides)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let processes = args.transport == TransportKind::Ipc;
    args.memory.budget().check_mission(&params, processes)?;
    let world = hgmp_model::world::World::new(&params)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.config.display())))?;
    let free = world.grid().free_tiles().len();
    let estimate = params.memory_estimate();
    let (needs, how) = if processes {
        (estimate.processes(), "as processes")
    } else {
        (estimate.in_process(), "in one process")
    };
    println!(
        "{}: ok: {} scheme, {}x{} grid ({} free tiles), {} agents, {} tasks, {} ticks, seed {}, \
         about {} of memory {how}",
        args.config.display(),
        params.scheme.name(),
        params.grid_width,
        params.grid_height,
        free,
        params.agent_count(),
        params.tasks,
        params.iterations,
        params.seed,
        hgmp_model::memory::show_bytes(needs)
    );
    Ok(())
}
