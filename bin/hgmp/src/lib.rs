//! The `hgmp` command line: a thin layer over the libraries. Bad input (config, override, map)
//! exits with code 2 and a message naming what is wrong; other failures exit with 1.
//!
//! It is a library too, so that a user's executable can register its own allocators and hand
//! over to the same command line ([`main_with`], `docs/allocators.md`): that executable is then
//! the one spawned for the world and every agent.

mod bridge_proc;
mod clean;
mod experiment;
mod experiment_faults;
mod hosts;
mod logging;
mod memory;
mod outputs;
mod procs;
mod replay;
mod report_files;
mod run;
mod scenario;
mod summary;
mod timings;
mod watch;

use clap::{Parser, Subcommand};
pub use hgmp_engine::alloc::Registry;
use hgmp_model::messages::Role;
use std::process::ExitCode;

/// HGMP: the hunter-and-gatherer multi-robot task allocation scheme (Dadvar et al., 2020).
#[derive(Parser, Debug)]
#[command(name = "hgmp", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one mission and print its summary.
    Run(run::RunArgs),
    /// Check a config file (and overrides) and print the mission it describes.
    Validate(run::ValidateArgs),
    /// The world server of a multi-process mission: creates its services, waits for its agents.
    World(procs::WorldCmd),
    /// A hunter process joining a mission.
    Hunter(procs::AgentCmd),
    /// A gatherer process joining a mission.
    Gatherer(procs::AgentCmd),
    /// A generalist process (single-type baseline) joining a mission.
    Generalist(procs::AgentCmd),
    /// This host's bridge to a mission whose world runs on another host, for several agents
    /// of this host (started as usual, without --connect): runs `hgmp-bridge agents`.
    Bridge(hosts::BridgeCmd),
    /// Read a recording (`hgmp run --record FILE.hgr`): its report, a verified replay, a GIF or PNG.
    Replay(replay::ReplayArgs),
    /// A live terminal view of a running multi-process mission (read-only; `q` quits the view).
    Watch(watch::WatchArgs),
    /// Reproduce the paper's experiments (section 5): sweeps of in-process missions, statistics.
    ///
    /// NAME: fairness (E1), margins-gatherer (E2), margins-hunter (E3), queue (E4), single-type
    /// (E5), all (the paper's five, E1-E5), comms (E6: the negotiation's latency, loss and range),
    /// faults (E7: agents killed, restarted, a recovery window), baselines (E8: every allocator
    /// against the paper's scheme), robustness (E1-E5 under each alternative reading of SPEC.md),
    /// or merge (hgmp experiment merge DIR... --out DIR: joins the outputs of `--shard` runs).
    Experiment(experiment::ExperimentArgs),
    /// Remove what dead missions left on this machine (a world killed with its launcher leaves
    /// its runtime folder, its name's lock and its shared memory), and say what was removed;
    /// never a live mission's files. Every mission's world does this as it starts.
    Clean(clean::CleanArgs),
    /// Run scenario files (a mission, its faults and [[expect]] checks) as real processes and
    /// report each expectation (exit code 1 if one fails; --junit for CI).
    Scenario(scenario::ScenarioArgs),
}

/// The exit codes, the same for every subcommand (`hgmp --help` shows them; so does the README).
const EXIT_CODES: &str = "\
Exit codes (every subcommand):
  0  done: the mission ran to its end and nothing degraded it (scenario: every check passed;
     replay --verify: identical)
  1  failed or interrupted: Ctrl-C (SIGINT) or SIGTERM to `hgmp run`, its world or an agent,
     the world killed, every agent lost (the report, if any, has complete: false); a scenario
     check that failed; a replay that differs or a recording cut short
  2  bad input: a config, override, map, flag, output path, fault that cannot fire, a mission
     name in use (or an agent's slot: a second process for it), a runtime folder that is not a
     folder, a mission too large for the machine, a world's host (--connect) of another build
     of hgmp (nothing was started)
  3  complete but degraded: an agent lost, a phase deadline missed, messages refused (the
     report's `degraded`)
Report flags (--json, --csv, --digests, --timings, --junit) take `-` for standard output (the
summary then goes to standard error).
Agent processes that the world or a signal told to leave print nothing: the launcher says why.";

/// An error of the user's input (exit code 2), of the run (exit code 1), or a mission that ran
/// to its end with results that may differ from the in-process run (exit code 3).
pub enum Failure {
    Input(String),
    Run(anyhow::Error),
    /// Exit code 3, with this message: the mission is complete, but degraded.
    Degraded(String),
    /// Exit code 1; what went wrong was said already (by another process).
    Quiet,
    /// Exit code 2; what was wrong with the input was said already (by another process).
    QuietInput,
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Run(e)
    }
}

/// The `hgmp` command line with the allocators of `registry` (the built-in ones and those the
/// calling executable registered): what `main` of `hgmp` and of a user's executable calls.
pub fn main_with(registry: Registry) -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(args, &registry),
        Command::Validate(args) => run::validate(args),
        Command::World(args) => procs::world(args),
        Command::Hunter(args) => procs::agent(Role::Hunter, args, &registry),
        Command::Gatherer(args) => procs::agent(Role::Gatherer, args, &registry),
        Command::Generalist(args) => procs::agent(Role::Generalist, args, &registry),
        Command::Bridge(args) => hosts::bridge(args),
        Command::Experiment(args) => experiment::experiment(args),
        Command::Scenario(args) => scenario::scenario(args),
        Command::Replay(args) => replay::replay(args, &registry),
        Command::Watch(args) => watch::watch(args),
        Command::Clean(args) => clean::clean(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            say_err(format_args!("error: {msg}"));
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            say_err(format_args!("error: {e:#}"));
            ExitCode::from(1)
        }
        Err(Failure::Degraded(msg)) => {
            say_err(format_args!("warning: {msg}"));
            ExitCode::from(3)
        }
        Err(Failure::Quiet) => ExitCode::from(1),
        Err(Failure::QuietInput) => ExitCode::from(2),
    }
}

/// A line on standard error; a closed pipe (`hgmp run ... 2>&1 | head`) is no reason to panic
/// before the launcher has cleaned up.
pub fn say_err(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// Text on standard output, as `print!` but without panicking on a closed pipe.
pub fn say_out(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}
