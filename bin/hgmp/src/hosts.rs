//! Agents on several hosts (`--listen`, `--remote`, `--connect`, `--zenoh-config`): the
//! options of `hgmp world` and of the agent commands that start a Zenoh bridge
//! (`hgmp_zenoh`) beside the process. Without them no Zenoh code runs.

use crate::Failure;
use clap::Args;
use hgmp_model::messages::AgentId;
use std::path::PathBuf;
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
    /// connection (up, no world listening) is left at once.
    #[arg(long, value_name = "SECONDS", default_value_t = hgmp_zenoh::DEFAULT_REJOIN_FOR.as_secs_f64())]
    pub rejoin_for: f64,
}

impl AgentHosts {
    /// `--rejoin-for`, checked.
    fn rejoin_for(&self) -> Result<Duration, Failure> {
        Duration::try_from_secs_f64(self.rejoin_for).map_err(|_| {
            Failure::Input(format!(
                "--rejoin-for {}: expected a number of seconds, 0 or more",
                self.rejoin_for
            ))
        })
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
    let v = hgmp_zenoh::parse_agents(text)?;
    if v.is_empty() {
        return Err("no agent named".into());
    }
    Ok(v)
}

/// A running bridge, if one was asked for.
pub struct Bridge(Option<hgmp_zenoh::BridgeHandle>);

impl Bridge {
    /// Wait for the bridge to hand the mission's end to the other hosts (the world's side).
    pub fn join(self) -> Result<(), Failure> {
        match self.0 {
            Some(b) => b
                .join()
                .map_err(|e| Failure::Run(anyhow::anyhow!("the zenoh bridge: {e}"))),
            None => Ok(()),
        }
    }

    /// The bridge's error, if it ended with one (it could not reach the world, ...).
    pub fn failed(self) -> Option<Failure> {
        let b = self.0?;
        // It waits for the world as long as the agent did: give it a moment to say why.
        let end = std::time::Instant::now() + Duration::from_secs(2);
        while !b.is_finished() && std::time::Instant::now() < end {
            std::thread::sleep(Duration::from_millis(20));
        }
        if !b.is_finished() {
            return None;
        }
        b.join()
            .err()
            .map(|e| Failure::Run(anyhow::anyhow!("the zenoh bridge: {e}")))
    }

    /// End the bridge (this host's agents are done) and wait for its cleanup.
    pub fn finish(self) -> Result<(), Failure> {
        match self.0 {
            Some(b) => b
                .finish()
                .map_err(|e| Failure::Run(anyhow::anyhow!("the zenoh bridge: {e}"))),
            None => Ok(()),
        }
    }
}

fn input(e: hgmp_zenoh::BridgeError) -> Failure {
    Failure::Input(e.to_string())
}

/// Start the world's host's bridge, if `--listen` or `--remote` asks for one; it tells the
/// world through `away` (the world's own handle) which remote agents are gone.
pub fn world_bridge(
    mission: &str,
    h: &WorldHosts,
    join: Duration,
    away: &hgmp_shm::Away,
) -> Result<Bridge, Failure> {
    let remote = match &h.remote {
        Some(text) => parse_agents(text).map_err(|e| Failure::Input(format!("--remote {e}")))?,
        None => Vec::new(),
    };
    if h.listen.is_empty() && h.zenoh_config.is_none() && remote.is_empty() {
        return Ok(Bridge(None));
    }
    if remote.is_empty() {
        return Err(Failure::Input(
            "--listen needs --remote: the agents that join from other hosts".into(),
        ));
    }
    let args = hgmp_zenoh::BridgeArgs {
        mission: mission.into(),
        side: hgmp_zenoh::Side::Home {
            remote,
            away: away.clone(),
        },
        zenoh: hgmp_zenoh::ZenohOpts {
            listen: h.listen.clone(),
            connect: Vec::new(),
            config: h.zenoh_config.clone(),
        },
        join_timeout: join,
        rejoin_for: Duration::ZERO,
    };
    Ok(Bridge(Some(hgmp_zenoh::spawn(args).map_err(input)?)))
}

/// Start this host's bridge for agent `me`, if `--connect` asks for one.
pub fn agent_bridge(
    mission: &str,
    me: AgentId,
    h: &AgentHosts,
    join: Duration,
) -> Result<Bridge, Failure> {
    if h.connect.is_empty() && h.zenoh_config.is_none() {
        return Ok(Bridge(None));
    }
    let args = hgmp_zenoh::BridgeArgs {
        mission: mission.into(),
        side: hgmp_zenoh::Side::Remote { local: vec![me] },
        zenoh: hgmp_zenoh::ZenohOpts {
            listen: Vec::new(),
            connect: h.connect.clone(),
            config: h.zenoh_config.clone(),
        },
        join_timeout: join,
        rejoin_for: h.rejoin_for()?,
    };
    Ok(Bridge(Some(hgmp_zenoh::spawn(args).map_err(input)?)))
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

pub fn bridge(cmd: BridgeCmd) -> Result<(), Failure> {
    let _span = crate::logging::init("bridge", cmd.log_dir.as_deref(), false)?;
    let local = parse_agents(&cmd.local).map_err(|e| Failure::Input(format!("--local {e}")))?;
    if cmd.hosts.connect.is_empty() && cmd.hosts.zenoh_config.is_none() {
        return Err(Failure::Input(
            "hgmp bridge needs --connect (or a --zenoh-config that connects)".into(),
        ));
    }
    hgmp_ipc::MissionEnv::new(&cmd.mission).map_err(|e| Failure::Input(e.to_string()))?;
    let args = hgmp_zenoh::BridgeArgs {
        mission: cmd.mission.clone(),
        side: hgmp_zenoh::Side::Remote { local },
        zenoh: hgmp_zenoh::ZenohOpts {
            listen: Vec::new(),
            connect: cmd.hosts.connect.clone(),
            config: cmd.hosts.zenoh_config.clone(),
        },
        join_timeout: Duration::from_millis(cmd.join_timeout_ms),
        rejoin_for: cmd.hosts.rejoin_for()?,
    };
    Bridge(Some(hgmp_zenoh::spawn(args).map_err(input)?)).join()
}
