//! What can be wrong with a recording, each error naming where (byte offset, record, tick).

use thiserror::Error;

/// Why a recording cannot be read, written or replayed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordError {
    #[error("not an HGMP recording (the first bytes are not the magic \"HGMPREC\")")]
    NotARecording,
    #[error("recording format version {found}; this hgmp reads {}", readable(*supported))]
    Version { found: u32, supported: u32 },
    #[error("the recording ends inside its header (byte {offset}): nothing to read")]
    NoHeader { offset: u64 },
    #[error("record {record} at byte {offset} is corrupt: {what}")]
    Corrupt {
        record: u64,
        offset: u64,
        what: String,
    },
    #[error("the header's configuration is invalid: {0}")]
    BadParams(String),
    #[error("{what}: {error}")]
    Io {
        what: String,
        #[source]
        error: std::io::Error,
    },
    /// The recorded allocator is a user's that the re-simulating executable has not registered.
    #[error("the recording's allocator {name:?} is not one this executable has: {error}")]
    Allocator {
        name: String,
        #[source]
        error: hgmp_engine::alloc::AllocError,
    },
    #[error("re-simulating the mission failed: {0}")]
    Simulation(String),
    #[error("drawing failed: {0}")]
    Draw(String),
}

/// `version 2`, or `versions 2 to 3` when older formats are read too.
fn readable(newest: u32) -> String {
    let oldest = crate::format::OLDEST_FORMAT;
    if oldest < newest {
        format!("versions {oldest} to {newest}")
    } else {
        format!("version {newest}")
    }
}

impl RecordError {
    pub(crate) fn io(what: impl Into<String>, error: std::io::Error) -> Self {
        RecordError::Io {
            what: what.into(),
            error,
        }
    }
}
