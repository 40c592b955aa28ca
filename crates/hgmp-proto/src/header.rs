//! The header every message starts with.

use iceoryx2::prelude::*;

pub use hgmp_model::wire::PROTOCOL_VERSION;

/// Who sent a message and when: receivers drop anything whose mission, version or tick is not
/// the one they expect, and check the sender against the port it came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Header")]
pub struct Header {
    /// [`mission_id`] of the mission's name.
    pub mission: u64,
    pub tick: u32,
    /// The sender's slot: agents in sender order (hunters, then gatherers; or generalists),
    /// `u32::MAX` for the world.
    pub sender: u32,
    pub version: u16,
    /// Which message this is (each module numbers its own kinds).
    pub kind: u16,
    pub _reserved: u32,
    /// When the sender made the message: its host's `CLOCK_MONOTONIC` in nanoseconds, or 0
    /// (`hgmp run --timings` is off). Only the timing report reads it; no rule depends on it.
    pub sent_ns: u64,
}

/// The world's sender slot.
pub const WORLD: u32 = u32::MAX;

impl Header {
    pub fn new(mission: u64, tick: u32, sender: u32, kind: u16) -> Self {
        Header {
            mission,
            tick,
            sender,
            version: PROTOCOL_VERSION,
            kind,
            _reserved: 0,
            sent_ns: 0,
        }
    }

    /// The same header with its send time (see [`Header::sent_ns`]).
    pub fn sent_at(self, sent_ns: u64) -> Self {
        Header { sent_ns, ..self }
    }
}

/// A stable 64-bit id of a mission name (FNV-1a), so that a message from another mission that
/// somehow reaches a port is recognised and dropped.
pub fn mission_id(name: &str) -> u64 {
    hgmp_model::wire::fnv1a(name.as_bytes())
}
