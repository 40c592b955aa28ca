//! Mission configuration: a TOML file plus `KEY=VALUE` overrides, turned into the validated
//! `hgmp_model::params::Params`, with an error that names the file, key, value and what is allowed.
//! It does not run anything. Every key is declared once, in `table.rs`: the reader, `keys()` (the
//! documentation, and `config/README.md`'s generated key table) and the recording's parameters
//! (`recorded_keys`) follow from it. Missing model keys take the paper's values
//! (`Params::paper()`); the `[runtime]` section (timeouts of the multi-process runtime,
//! `Runtime`) is not part of `Params`, cannot change a mission's results, and defaults to
//! `Runtime::default()`. `expect` reads and evaluates the checks of scenario files.
#![forbid(unsafe_code)]

mod codec;
pub mod docs;
mod entry;
mod error;
pub mod expect;
mod fault_fit;
pub mod faults;
mod fields;
pub mod files;
mod grid;
mod keys;
mod overrides;
mod raw;
mod record;
mod schema;
mod suggest;
mod table;
mod validate;
pub mod write;

use std::path::Path;

use hgmp_model::params::Params;
use toml::Table;

pub use docs::key_table;
pub use error::{ConfigError, Origin};
pub use keys::{KeyDoc, Kind, keys};
pub use record::{Encoding, FIRST_FORMAT, Recorded, RecordedKey, Slot, recorded_keys};

use error::Origins;

/// The settings of the multi-process runtime (`[runtime]`): how long processes wait for each
/// other. They are not part of `Params` and do not change a mission's results, only whether and
/// when a run gives up on a process that is too slow or gone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Runtime {
    /// `runtime.phase_deadline_ms`: how long the world waits for every live agent to finish a
    /// phase before it carries on without the missing ones (and says who missed what).
    pub phase_deadline_ms: u64,
    /// `runtime.join_timeout_ms`: how long the world waits for all agents to join before it
    /// names the missing ones and exits.
    pub join_timeout_ms: u64,
    /// `runtime.world_timeout_ms`: how long an agent waits without hearing from its world
    /// before it exits with a message.
    pub world_timeout_ms: u64,
    /// `runtime.spin_us`: microseconds the world busy-polls for the agents' replies of a phase
    /// before it blocks (0: always block).
    pub spin_us: u64,
    /// `runtime.fuse_phases`: an agent sends a phase's results with its reply to the previous
    /// phase when they need nothing from the others (same results, fewer round trips).
    pub fuse_phases: bool,
}

impl Default for Runtime {
    /// The documented defaults of `keys()`.
    fn default() -> Self {
        Runtime {
            phase_deadline_ms: 5000,
            join_timeout_ms: 20_000,
            world_timeout_ms: 10_000,
            spin_us: 0,
            fuse_phases: true,
        }
    }
}

/// A whole configuration: the model's parameters and the runtime's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// What the model runs; the only part that determines a mission's results.
    pub params: Params,
    /// How the multi-process runtime waits; never changes the results.
    pub runtime: Runtime,
    /// `[[faults]]`: what the launcher does to agents, and when.
    pub faults: Vec<hgmp_model::faults::FaultSpec>,
    /// `[restart]`: when the launcher restarts a lost agent.
    pub restart: faults::Restart,
    /// `[[expect]]`: what `hgmp scenario` checks.
    pub expect: Vec<expect::Expectation>,
}

impl Mission {
    /// The paper's mission with the runtime's defaults, no faults and nothing to check: what
    /// an empty config gives.
    pub(crate) fn defaults() -> Mission {
        Mission {
            params: Params::paper(),
            runtime: Runtime::default(),
            faults: Vec::new(),
            restart: Default::default(),
            expect: Vec::new(),
        }
    }
}

/// Read the config file at `path`, apply `overrides`, validate; the model's part only.
///
/// A relative `grid.map` is resolved against the directory of `path`.
pub fn load(path: &Path, overrides: &[String]) -> Result<Params, ConfigError> {
    load_mission(path, overrides).map(|m| m.params)
}

/// Parse config `text` (no file name in messages), apply `overrides`, validate; the model's part
/// only.
///
/// A relative `grid.map` is resolved against `base_dir`.
pub fn parse(text: &str, base_dir: &Path, overrides: &[String]) -> Result<Params, ConfigError> {
    parse_mission(text, base_dir, overrides).map(|m| m.params)
}

/// As `load`, with the `[runtime]` settings too.
pub fn load_mission(path: &Path, overrides: &[String]) -> Result<Mission, ConfigError> {
    let text = files::read_text(path, files::CONFIG).map_err(|error| ConfigError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    run(&text, Origin::File(path.to_path_buf()), base_dir, overrides)
}

/// As `parse`, with the `[runtime]` settings too.
pub fn parse_mission(
    text: &str,
    base_dir: &Path,
    overrides: &[String],
) -> Result<Mission, ConfigError> {
    run(text, Origin::Text, base_dir, overrides)
}

fn run(
    text: &str,
    file: Origin,
    base_dir: &Path,
    overrides: &[String],
) -> Result<Mission, ConfigError> {
    let mut table: Table = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        origin: file.clone(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    let (faults, restart, expect) = faults::take(&mut table, &file)?;
    let mut origins = Origins::new(file);
    overrides::apply(&mut table, overrides, &mut origins)?;
    let raw = schema::check(&table, &origins)?;
    let mut mission = validate::validate(&raw, &origins, base_dir)?;
    // The one statement of every limit (`hgmp_model::limits`) agrees with the checks above,
    // which say more (the origin of a value, the rule it broke).
    debug_assert_eq!(mission.params.check(), Ok(()));
    faults::check_all(&faults, &restart, &mission.params, &origins.file())?;
    mission.faults = faults;
    mission.restart = restart;
    mission.expect = expect;
    Ok(mission)
}
