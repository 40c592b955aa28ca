//! `hgmp-bridge`: a host's bridge between a mission's iceoryx2 services and the other hosts,
//! over Zenoh (`hgmp_zenoh`), as a process of its own. `hgmp` starts it, found beside itself,
//! for `hgmp world --listen`, `hgmp <agent> --connect`, `hgmp bridge` and `hgmp watch --connect`,
//! so that `hgmp` itself never links Zenoh (docs/architecture.md, "The bridge, a process of its
//! own"). Bad input exits with code 2 and a message naming what is wrong; other failures with 1.

mod parent;
mod watch;

use clap::{Args, Parser, Subcommand};
use hgmp_model::messages::AgentId;
use hgmp_zenoh::{BridgeArgs, BridgeError, Side, ZenohOpts};
use parent::{Outcome, Parent};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// HGMP's bridge between hosts (Zenoh). `hgmp` starts it; by hand, `hgmp-bridge agents` is
/// `hgmp bridge`.
#[derive(Parser, Debug)]
#[command(name = "hgmp-bridge", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The world's host: stand in for the agents that join from other hosts (`hgmp world
    /// --listen ... --remote ...` starts it).
    World(WorldSide),
    /// A host of agents whose world runs elsewhere: a proxy world for them (`hgmp <agent>
    /// --connect` and `hgmp bridge` start it).
    Agents(AgentsSide),
    /// Watch a mission on another host: its mission file and live frames, to standard output
    /// (`hgmp watch --connect` starts it and draws them).
    Watch(WatchSide),
}

/// What every side takes.
#[derive(Args, Debug)]
struct Common {
    /// The mission.
    #[arg(long)]
    mission: String,
    /// A Zenoh JSON5 config file (endpoints, scouting, TLS); the endpoints given add to it.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// How long to wait for the world (its services here, its answer over Zenoh), in ms.
    #[arg(long, default_value = "20000", value_name = "MS")]
    join_timeout_ms: u64,
    /// Write this process's log to DIR/<--log-name>.log.
    #[arg(long, value_name = "DIR")]
    log_dir: Option<PathBuf>,
    /// The log file's name in --log-dir (and the tag of every line).
    #[arg(long, default_value = "bridge", value_name = "NAME")]
    log_name: String,
    /// Started by `hgmp` (pid PID): die with it, finish when standard input closes, and say on
    /// standard output that the bridge is up, or why it failed.
    #[arg(long, value_name = "PID", hide = true)]
    parent: Option<u32>,
    /// The parent was started by `hgmp run`: standard error shows only errors.
    #[arg(long, hide = true)]
    launched: bool,
}

#[derive(Args, Debug)]
struct WorldSide {
    #[command(flatten)]
    common: Common,
    /// The agents that join from other hosts (`gatherer:1,hunter:3`).
    #[arg(long, value_name = "AGENTS")]
    remote: String,
    /// Listen on this Zenoh endpoint (`tcp/0.0.0.0:7447`; repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
}

#[derive(Args, Debug)]
struct AgentsSide {
    #[command(flatten)]
    common: Common,
    /// The agents that run on this host (`gatherer:1,hunter:3`), each started as on one host.
    #[arg(long, value_name = "AGENTS")]
    local: String,
    /// The world's host's endpoint (`tcp/HOST:7447`; repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// When the world's host goes out of reach, wait this many seconds for it to come back
    /// before this host's agents leave (0: at once).
    #[arg(long, value_name = "SECONDS", default_value_t = hgmp_zenoh::DEFAULT_REJOIN_FOR.as_secs_f64())]
    rejoin_for: f64,
}

#[derive(Args, Debug)]
struct WatchSide {
    #[command(flatten)]
    common: Common,
    /// The world's host's endpoint (`tcp/HOST:7447`; repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
}

/// A failure: bad input (exit code 2) or of the run (1).
pub enum Failure {
    Input(String),
    Run(String),
}

fn agents(flag: &str, text: &str) -> Result<Vec<AgentId>, Failure> {
    let v = AgentId::parse_list(text).map_err(|e| Failure::Input(format!("{flag} {e}")))?;
    if v.is_empty() {
        return Err(Failure::Input(format!("{flag}: no agent named")));
    }
    Ok(v)
}

impl Common {
    /// The bridge's arguments on `side`, the mission's name checked.
    fn args(
        &self,
        side: Side,
        zenoh: ZenohOpts,
        rejoin_for: Duration,
    ) -> Result<BridgeArgs, Failure> {
        hgmp_shm::MissionEnv::new(&self.mission).map_err(|e| Failure::Input(e.to_string()))?;
        Ok(BridgeArgs {
            mission: self.mission.clone(),
            side,
            zenoh,
            join_timeout: Duration::from_millis(self.join_timeout_ms),
            rejoin_for,
        })
    }
}

/// Start the bridge on a thread and wait for its end, or for the parent to ask for it.
fn bridge(args: BridgeArgs, parent: &Parent) -> Result<(), Failure> {
    // What fails before the bridge runs is what the user gave: the Zenoh config, endpoints
    // or certificates (a session that cannot open), the mission, builds of hgmp that differ
    // between the hosts. A world's host that does not answer, or answers with a file that
    // cannot be read, is a failure of the run, as when the bridge runs.
    let handle = hgmp_zenoh::spawn(args).map_err(|e| match e {
        BridgeError::NoWorld(..) | BridgeError::BadMissionFile(_) => Failure::Run(e.to_string()),
        e => Failure::Input(e.to_string()),
    })?;
    let stopper = handle.stopper();
    parent.up(move || stopper.stop());
    handle.join().map_err(|e| Failure::Run(e.to_string()))
}

fn world(w: WorldSide, parent: &Parent) -> Result<(), Failure> {
    let remote = agents("--remote", &w.remote)?;
    let zenoh = ZenohOpts {
        listen: w.listen,
        connect: Vec::new(),
        config: w.common.zenoh_config.clone(),
    };
    bridge(
        w.common
            .args(Side::Home { remote }, zenoh, Duration::ZERO)?,
        parent,
    )
}

fn host(a: AgentsSide, parent: &Parent) -> Result<(), Failure> {
    let local = agents("--local", &a.local)?;
    if a.connect.is_empty() && a.common.zenoh_config.is_none() {
        return Err(Failure::Input(
            "a host of agents needs --connect (or a --zenoh-config that connects)".into(),
        ));
    }
    let rejoin_for = Duration::try_from_secs_f64(a.rejoin_for).map_err(|_| {
        Failure::Input(format!(
            "--rejoin-for {}: expected a number of seconds, 0 or more",
            a.rejoin_for
        ))
    })?;
    let zenoh = ZenohOpts {
        listen: Vec::new(),
        connect: a.connect,
        config: a.common.zenoh_config.clone(),
    };
    bridge(
        a.common.args(Side::Remote { local }, zenoh, rejoin_for)?,
        parent,
    )
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let common = match &cli.command {
        Command::World(w) => &w.common,
        Command::Agents(a) => &a.common,
        Command::Watch(w) => &w.common,
    };
    let parent = Parent::new(common.parent);
    let span = hgmp_log::init(&common.log_name, common.log_dir.as_deref(), common.launched)
        .map_err(|e| Failure::Input(e.to_string()));
    let result = span.and_then(|_span| match cli.command {
        Command::World(w) => world(w, &parent),
        Command::Agents(a) => host(a, &parent),
        Command::Watch(w) => watch::watch(w.common, w.connect, &parent),
    });
    parent.end(match result {
        Ok(()) => Outcome::Done,
        Err(Failure::Input(why)) => Outcome::Input(why),
        Err(Failure::Run(why)) => Outcome::Run(why),
    })
}
