//! Gatherer -> gatherer: the messages of a gatherer-side allocator (CBBA's consensus, a user's
//! own), sent in phase 3 (publish/subscribe: every gatherer publishes one slice a tick, every
//! gatherer subscribes and keeps the messages addressed to it). One item per entry of a
//! message; a message without entries is one item with `entries = 0`.

use crate::header::Header;
use iceoryx2::prelude::*;

/// Header kinds of this module.
pub mod kind {
    pub const PEER: u16 = 40;
}

/// One entry of a gatherer-to-gatherer message (`hgmp_model::messages::PeerMessage`).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Peer")]
pub struct PeerWire {
    pub header: Header,
    /// Sender and receiver, as gatherer indices.
    pub from: u32,
    pub to: u32,
    /// The message's number among the sender's of this tick, and how many entries it has.
    pub message: u32,
    pub entries: u32,
    pub task: u32,
    pub agent: u32,
    pub tick: u32,
    pub _reserved: u32,
    pub value: f64,
}
