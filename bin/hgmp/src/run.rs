//! `hgmp run` and `hgmp validate`.

use crate::{Failure, summary};
use anyhow::Context;
use clap::{Args, ValueEnum};
use hgmp_model::params::Params;
use std::path::PathBuf;

/// How agents are run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TransportKind {
    /// Every agent's state machine in this process (deterministic reference, fastest).
    Inproc,
}

/// Where the mission comes from: a config file and overrides.
#[derive(Args, Debug)]
pub struct ConfigArgs {
    /// Mission config (TOML); keys are documented in config/README.md. Without it, the paper's
    /// defaults.
    #[arg(long, short)]
    pub config: Option<PathBuf>,
    /// Override a config key, e.g. `--set gatherer.queue=10` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// The mission seed (overrides `mission.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

impl ConfigArgs {
    pub fn load(&self) -> Result<Params, Failure> {
        let mut overrides = self.overrides.clone();
        if let Some(seed) = self.seed {
            overrides.push(format!("mission.seed={seed}"));
        }
        let parsed = match &self.config {
            Some(path) => hgmp_config::load(path, &overrides),
            None => hgmp_config::parse("", std::path::Path::new("."), &overrides),
        };
        parsed.map_err(|e| Failure::Input(e.to_string()))
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// How agents run.
    #[arg(long, value_enum, default_value = "inproc")]
    pub transport: TransportKind,
    /// Write the full report as JSON to this file.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write one CSV row per agent to this file.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write the world's digest after every tick to this file (`tick digest`, one per line), to
    /// compare two runs or two transports tick by tick.
    #[arg(long, value_name = "PATH")]
    pub digests: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// The config file to check.
    pub config: PathBuf,
    /// Override a config key (repeatable), checked like the file.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let params = args.config.load()?;
    let mut digests = String::new();
    let record = args.digests.is_some();
    let report = match args.transport {
        TransportKind::Inproc => hgmp_engine::run_inproc_observed(&params, |w| {
            if record {
                digests.push_str(&hgmp_engine::digest_line(w));
            }
        })
        .map_err(|e| Failure::Input(e.to_string()))?,
    };
    if let Some(path) = &args.digests {
        std::fs::write(path, &digests).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.json {
        let text = hgmp_engine::output::to_json(&params, &report);
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        let text = hgmp_engine::output::to_csv(&report).context("formatting the CSV")?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    if !args.quiet {
        print!("{}", summary::render(&params, &report));
    }
    Ok(())
}

pub fn validate(args: ValidateArgs) -> Result<(), Failure> {
    let params = hgmp_config::load(&args.config, &args.overrides)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let world = hgmp_model::world::World::new(&params)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.config.display())))?;
    let free = world.grid().free_tiles().len();
    println!(
        "{}: ok: {} scheme, {}x{} grid ({} free tiles), {} agents, {} tasks, {} ticks, seed {}",
        args.config.display(),
        params.scheme.name(),
        params.grid_width,
        params.grid_height,
        free,
        params.agent_count(),
        params.tasks,
        params.iterations,
        params.seed
    );
    Ok(())
}
