//! Gatherer -> hunter: the readiness message of phase 3 (publish/subscribe, every gatherer
//! publishes, every hunter subscribes and keeps those addressed to it) and the responses of
//! phase 4 (request/response, the gatherer is the server).

use crate::header::Header;
use iceoryx2::prelude::*;

/// Header kinds of this module.
pub mod kind {
    pub const READINESS: u16 = 20;
    pub const RESPONSE: u16 = 21;
}

/// "Gatherer `gatherer` wants to negotiate for task `task` of hunter `hunter`."
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Readiness")]
pub struct ReadinessWire {
    pub header: Header,
    pub gatherer: u32,
    pub hunter: u32,
    pub task: u32,
    pub _reserved: u32,
}

/// Response numbers of [`ResponseWire::response`].
pub mod response {
    pub const ACCEPT: u32 = 1;
    pub const REJECT: u32 = 2;
    pub const BID: u32 = 3;
    pub const ACK: u32 = 4;
    /// The request did not fit the gatherer's state.
    pub const REFUSED: u32 = 5;
    /// The request was taken, but nothing reaches the hunter (an imperfect network lost the
    /// answer, or the request came too late to be answered; SPEC section 12).
    pub const NOTHING: u32 = 6;
    /// A sequential single-item auction's bid: a marginal path cost (finite, >= 0) in `bid`.
    pub const COST: u32 = 7;
}

/// A gatherer's answer to a hunter's request.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Response")]
pub struct ResponseWire {
    pub header: Header,
    pub response: u32,
    /// The hunter whose request this answers.
    pub hunter: u32,
    pub bid: f64,
}
