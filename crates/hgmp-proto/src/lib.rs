//! The wire types of the multi-process runtime: fixed-size `#[repr(C)]` messages that iceoryx2
//! moves through shared memory without copying or serialising, one module per direction, and
//! their checked conversion from and to the model's own messages (`hgmp_model::messages`).
//!
//! This crate does not open services or know about processes; it only says what the bytes are.
//! Every message carries a [`Header`]: mission id, protocol version, tick and sender, which the
//! receiver checks before it believes anything else in the message.

pub mod agent_to_world;
pub mod convert;
pub mod gatherer_to_gatherer;
pub mod gatherer_to_hunter;
pub mod header;
pub mod hunter_to_gatherer;
pub mod world_to_agent;

pub use convert::ProtoError;
pub use header::{Header, PROTOCOL_VERSION, mission_id};

/// "No value" in fields that hold a tile, task or agent index.
pub const NONE: u32 = u32::MAX;

/// Most tiles an agent may step through in one tick (`agents.speed.*` is at most 10).
pub const MAX_STEPS: usize = hgmp_model::limits::MAX_STEPS;

/// Most tasks a gatherer can gather in one tick (its start tile and one per step).
pub const MAX_GATHERED: usize = MAX_STEPS + 1;

/// Most gatherers in a mission (`agents.gatherers` is at most 1024): the size of the
/// participants bit set of a negotiation report.
pub const MAX_GATHERERS: usize = hgmp_model::limits::MAX_GATHERERS;

/// Most gatherers a hunter names as fallen silent to it in one tick (`ToWorld::silent_len`); a
/// hunter asks each of them nothing more that tick, so naming more takes more reply deadlines.
pub const MAX_SILENT: usize = 16;
