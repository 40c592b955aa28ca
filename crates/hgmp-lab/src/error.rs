//! The errors of planning, running and merging experiments. `LabError::is_input` tells the
//! user's mistakes (bad seeds, shard, experiment name, config, shard files) from failed runs.

use std::io;
use std::path::PathBuf;

use hgmp_model::memory::show_bytes;
use thiserror::Error;

/// Why an experiment could not be planned, run, written or merged.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LabError {
    /// `--seeds` or `--missions` does not give a usable seed range.
    #[error("seed range `{text}`: {reason}")]
    BadSeeds { text: String, reason: String },

    /// `--shard` is not `I/N` with 1 <= I <= N, or has more shards than seeds.
    #[error("shard `{text}`: {reason}")]
    BadShard { text: String, reason: String },

    /// An experiment name that does not exist.
    #[error("unknown experiment `{name}` (known: {known})")]
    UnknownExperiment { name: String, known: String },

    /// A `--set` override of a key that the experiment itself varies.
    #[error("`--set {key}=...` conflicts with experiment {experiment}, which sets `{key}` itself")]
    Conflict { key: String, experiment: String },

    /// An option out of its range (`--degree`, `--d0`, `--cells`, `--jobs`).
    #[error("{0}")]
    BadOption(String),

    /// The config file or an override was refused.
    #[error(transparent)]
    Config(#[from] hgmp_config::ConfigError),

    /// A mission of the plan cannot be built (e.g. not enough free tiles).
    #[error("{what}: {source}")]
    World {
        what: String,
        source: hgmp_model::world::WorldError,
    },

    /// The missions run at once would need more memory than the budget (`--max-memory`).
    #[error(
        "{what}: a mission needs about {} of memory, {} for the {at_once} run at once (--jobs), \
         more than the budget of {}: lower --jobs, make the missions smaller, or raise the \
         budget with --max-memory",
        show_bytes(*each),
        show_bytes(each.saturating_mul(*at_once as u64)),
        show_bytes(*budget)
    )]
    Memory {
        what: String,
        each: u64,
        at_once: usize,
        budget: u64,
    },

    /// A mission failed while running.
    #[error("{what}: {source}")]
    Mission {
        what: String,
        source: hgmp_engine::EngineError,
    },

    /// A mission run by another runtime (the multi-process one) failed.
    #[error("{what}: {reason}")]
    Runtime { what: String, reason: String },

    /// The worker threads could not be started.
    #[error("starting {jobs} worker threads: {reason}")]
    Threads { jobs: usize, reason: String },

    /// A file given to read (a shard's output) could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },

    /// A figure could not be drawn.
    #[error("drawing figure {name}: {reason}")]
    Figure { name: String, reason: String },

    /// An output file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },

    /// A file to merge is not what an experiment writes.
    #[error("{}: {reason}", path.display())]
    BadFile { path: PathBuf, reason: String },

    /// The shards given to `merge` do not make one run.
    #[error("merge: {0}")]
    Merge(String),

    /// A per-mission table lacks a column or holds a value that is not a number.
    #[error("table {table}: {reason}")]
    Table { table: String, reason: String },
}

impl LabError {
    /// Whether this is a mistake in the user's input (exit code 2), not a failed run.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            LabError::Mission { .. }
                | LabError::Runtime { .. }
                | LabError::Threads { .. }
                | LabError::Write { .. }
                | LabError::Figure { .. }
        )
    }
}
