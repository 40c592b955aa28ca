//! Agents on several hosts (`--listen`, `--remote`, `--connect`, `--zenoh-config`): the
//! options of `hgmp world` and of the agent commands that start this host's Zenoh bridge, a
//! process of its own (`hgmp-bridge`, `bridge_proc.rs`) beside this one. Without them no
//! bridge starts.

use crate::Failure;
use crate::bridge_proc::BridgeProc;
use clap::Args;
use hgmp_model::messages::AgentId;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The world's side: where remote agents connect, and which agents run elsewhere.
#[derive(Args, Debug, Default)]
pub struct WorldHosts {
    /// Listen for agents on other hosts on this Zenoh endpoint (`tcp/0.0.0.0:7447`;
    /// repeatable). Needs --remote.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// The agents that join from other hosts (`gatherer:1,hunter:3`); the world waits for
    /// them as for local ones.
    #[arg(long, value_name = "AGENTS")]
    pub remote: Option<String>,
    /// A Zenoh JSON5 config file (endpoints, scouting, TLS); --listen adds to it. Multicast
    /// scouting stays off unless the file sets it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
}

impl WorldHosts {
    /// Whether any of these options is given.
    pub fn wanted(&self) -> bool {
        !self.listen.is_empty() || self.remote.is_some() || self.zenoh_config.is_some()
    }

    /// The agents named by --remote (none without it), checked against the mission: each
    /// must be one of its agents, and no fault may target one (faults are signals to this
    /// host's processes).
    pub fn remote_agents(
        &self,
        params: &hgmp_model::params::Params,
        faults: &[hgmp_model::faults::FaultSpec],
        config_faults: &[hgmp_model::faults::FaultSpec],
    ) -> Result<Vec<AgentId>, Failure> {
        let Some(text) = &self.remote else {
            return Ok(Vec::new());
        };
        let why = "runs on another host: faults are signals to this host's processes";
        named_agents("--remote", text, params, faults, config_faults, why)
    }

    /// The same options for the world process a launcher starts (paths made absolute).
    pub fn world_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        for e in &self.listen {
            out.extend(["--listen".to_string(), e.clone()]);
        }
        if let Some(r) = &self.remote {
            out.extend(["--remote".to_string(), r.clone()]);
        }
        if let Some(f) = &self.zenoh_config {
            let abs = std::path::absolute(f).unwrap_or_else(|_| f.clone());
            out.extend([
                "--zenoh-config".to_string(),
                abs.to_string_lossy().into_owned(),
            ]);
        }
        out
    }
}

/// An agent's side: the world's host to connect to.
#[derive(Args, Debug, Default)]
pub struct AgentHosts {
    /// The world runs on another host: connect to it on this Zenoh endpoint
    /// (`tcp/HOST:7447`; repeatable). This process then also runs the host's bridge.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A Zenoh JSON5 config file; --connect adds to it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// When the world's host goes out of reach (a partition), wait this many seconds for it
    /// to come back, then this host's agents rejoin on their own (the world lost them
    /// meanwhile); past it they leave. 0: leave at once. A world's host that refuses the
    /// connection (up, no world listening) is left at once. [default: 60, the bridge's]
    #[arg(long, value_name = "SECONDS")]
    pub rejoin_for: Option<f64>,
}

impl AgentHosts {
    /// Whether any of these options is given.
    fn wanted(&self) -> bool {
        !self.connect.is_empty() || self.zenoh_config.is_some()
    }

    /// The bridge's options for these (`--connect`, `--zenoh-config`, `--rejoin-for`).
    fn bridge_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        for e in &self.connect {
            out.extend(["--connect".to_string(), e.clone()]);
        }
        if let Some(f) = &self.zenoh_config {
            out.extend(["--zenoh-config".to_string(), path_arg(f)]);
        }
        if let Some(r) = self.rejoin_for {
            out.extend(["--rejoin-for".to_string(), r.to_string()]);
        }
        out
    }
}

fn path_arg(f: &Path) -> String {
    std::path::absolute(f)
        .unwrap_or_else(|_| f.to_path_buf())
        .to_string_lossy()
        .into_owned()
}

/// Where this host's bridge logs, as the process that starts it does.
pub struct Logs<'a> {
    pub dir: Option<&'a Path>,
    pub name: String,
    /// Under `hgmp run`: standard error shows only errors.
    pub launched: bool,
}

impl Logs<'_> {
    fn args(&self) -> Vec<String> {
        let mut out = vec!["--log-name".to_string(), self.name.clone()];
        if let Some(d) = self.dir {
            out.extend(["--log-dir".to_string(), path_arg(d)]);
        }
        if self.launched {
            out.push("--launched".into());
        }
        out
    }
}

/// The agents `text` names for `flag` (`gatherer:1,hunter:3`), checked against the mission:
/// each must be one of its agents, and no fault may target one (`why`: the launcher cannot
/// signal it).
pub fn named_agents(
    flag: &str,
    text: &str,
    params: &hgmp_model::params::Params,
    faults: &[hgmp_model::faults::FaultSpec],
    config_faults: &[hgmp_model::faults::FaultSpec],
    why: &str,
) -> Result<Vec<AgentId>, Failure> {
    let named = parse_agents(text).map_err(|e| Failure::Input(format!("{flag} {e}")))?;
    for a in &named {
        if params.slot_of(*a).is_none() {
            return Err(Failure::Input(format!(
                "{flag} {a}: the mission has no such agent"
            )));
        }
    }
    for f in faults.iter().chain(config_faults) {
        if let hgmp_model::faults::Target::Agent(a) = f.target
            && named.contains(&a)
        {
            return Err(Failure::Input(format!("a fault targets {a}, which {why}")));
        }
    }
    Ok(named)
}

fn parse_agents(text: &str) -> Result<Vec<AgentId>, String> {
    let v = AgentId::parse_list(text)?;
    if v.is_empty() {
        return Err("no agent named".into());
    }
    Ok(v)
}

/// A running bridge, if one was asked for.
pub struct Bridge(Option<BridgeProc>);

impl Bridge {
    /// Wait for the bridge to hand the mission's end to the other hosts (the world's side).
    pub fn join(self) -> Result<(), Failure> {
        self.0.map_or(Ok(()), BridgeProc::join)
    }

    /// The bridge's error, if it ended with one (it could not reach the world, ...).
    pub fn failed(self) -> Option<Failure> {
        self.0?.failed()
    }

    /// End the bridge (this host's agents are done) and wait for its cleanup.
    pub fn finish(self) -> Result<(), Failure> {
        self.0.map_or(Ok(()), BridgeProc::finish)
    }
}

/// How long a bridge may take to say it is up beyond its wait for the world's host.
const UP_MARGIN: Duration = Duration::from_secs(10);

/// Start the world's host's bridge, if `--listen` or `--remote` asks for one; it tells the
/// world through the mission's bells file which remote agents are gone. The agents it stands
/// in for, for the world's `WorldArgs::remote`.
pub fn world_bridge(
    mission: &str,
    h: &WorldHosts,
    join: Duration,
    logs: &Logs<'_>,
) -> Result<(Bridge, Vec<AgentId>), Failure> {
    let remote = match &h.remote {
        Some(text) => parse_agents(text).map_err(|e| Failure::Input(format!("--remote {e}")))?,
        None => Vec::new(),
    };
    if h.listen.is_empty() && h.zenoh_config.is_none() && remote.is_empty() {
        return Ok((Bridge(None), remote));
    }
    if remote.is_empty() {
        return Err(Failure::Input(
            "--listen needs --remote: the agents that join from other hosts".into(),
        ));
    }
    let mut args = vec!["--mission".to_string(), mission.into()];
    args.extend(h.world_args());
    args.extend(["--join-timeout-ms".into(), join.as_millis().to_string()]);
    args.extend(logs.args());
    let p = BridgeProc::start("world", &args, UP_MARGIN)?;
    Ok((Bridge(Some(p)), remote))
}

/// Start this host's bridge for agent `me`, if `--connect` asks for one.
pub fn agent_bridge(
    mission: &str,
    me: AgentId,
    h: &AgentHosts,
    join: Duration,
    logs: &Logs<'_>,
) -> Result<Bridge, Failure> {
    if !h.wanted() {
        return Ok(Bridge(None));
    }
    let mut args = vec!["--mission".to_string(), mission.into()];
    args.extend(["--local".to_string(), me.to_string()]);
    args.extend(h.bridge_args());
    args.extend(["--join-timeout-ms".into(), join.as_millis().to_string()]);
    args.extend(logs.args());
    // The bridge opens its session and fetches the mission file from the world's host (its
    // versions checked) before it says it is up, each trying until the join timeout.
    let p = BridgeProc::start("agents", &args, join * 2 + UP_MARGIN)?;
    Ok(Bridge(Some(p)))
}

/// `hgmp bridge`: this host's bridge for several of its agents.
#[derive(Args, Debug)]
pub struct BridgeCmd {
    /// The mission (its world runs on the host of --connect).
    #[arg(long)]
    pub mission: String,
    /// The agents that run on this host (`gatherer:1,hunter:3`), each started as usual
    /// (`hgmp gatherer --mission M --id 1`, without --connect).
    #[arg(long, value_name = "AGENTS")]
    pub local: String,
    #[command(flatten)]
    pub hosts: AgentHosts,
    /// How long to wait for the world's host to answer, in milliseconds.
    #[arg(long, default_value = "20000", value_name = "MS")]
    pub join_timeout_ms: u64,
    /// Write this process's log to DIR/bridge.log.
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
}

/// `hgmp bridge` is `hgmp-bridge agents` with the same options: this process becomes it.
pub fn bridge(cmd: BridgeCmd) -> Result<(), Failure> {
    use std::os::unix::process::CommandExt;
    let exe = crate::bridge_proc::exe()?;
    let mut args = vec![
        "--mission".to_string(),
        cmd.mission,
        "--local".into(),
        cmd.local,
    ];
    args.extend(cmd.hosts.bridge_args());
    args.extend(["--join-timeout-ms".into(), cmd.join_timeout_ms.to_string()]);
    if let Some(d) = &cmd.log_dir {
        args.extend(["--log-dir".to_string(), path_arg(d)]);
    }
    let e = std::process::Command::new(&exe)
        .arg("agents")
        .args(&args)
        .exec();
    Err(Failure::Run(anyhow::anyhow!(
        "starting {}: {e}",
        exe.display()
    )))
}
