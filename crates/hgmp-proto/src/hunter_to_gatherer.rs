//! Hunter -> gatherer: the requests of phase 4 (offers, bid requests, awards, regrets), sent
//! over request/response to the gatherer's server.

use crate::header::Header;
use iceoryx2::prelude::*;

/// Header kinds of this module.
pub mod kind {
    pub const REQUEST: u16 = 30;
}

/// Request numbers of [`RequestWire::request`].
pub mod request {
    pub const OFFER: u32 = 1;
    pub const BID_REQUEST: u32 = 2;
    pub const AWARD: u32 = 3;
    pub const REGRET: u32 = 4;
}

/// One request of a bargain or an auction.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Request")]
pub struct RequestWire {
    pub header: Header,
    pub request: u32,
    pub hunter: u32,
    pub task: u32,
    /// Offers: the index of the offer (0, 1, 2).
    pub index: u32,
    /// Offers and awards: the gatherer's share P^g.
    pub share_gatherer: f64,
}
