//! Gatherers -> hunters: readiness messages, and responses to offers, bid requests and awards.

use super::*;
use crate::gatherer_to_hunter::{ReadinessWire, ResponseWire, response};
use crate::header::Header;
use hgmp_model::messages::{GathererResponse, Readiness};

pub fn readiness_to_wire(h: Header, r: &Readiness) -> ReadinessWire {
    ReadinessWire {
        header: h,
        gatherer: r.gatherer,
        hunter: r.hunter,
        task: r.task,
        _reserved: 0,
    }
}

pub fn readiness_from_wire(w: &ReadinessWire) -> Readiness {
    Readiness {
        gatherer: w.gatherer,
        hunter: w.hunter,
        task: w.task,
    }
}

/// A response; `None` (the request did not fit the gatherer's state) goes out as REFUSED.
pub fn response_to_wire(h: Header, hunter: u32, r: Option<&GathererResponse>) -> ResponseWire {
    let (resp, bid) = match r {
        Some(GathererResponse::Accept) => (response::ACCEPT, 0.0),
        Some(GathererResponse::Reject) => (response::REJECT, 0.0),
        Some(GathererResponse::Bid(b)) => (response::BID, *b),
        Some(GathererResponse::Ack) => (response::ACK, 0.0),
        Some(GathererResponse::Cost(c)) => (response::COST, *c),
        None => (response::REFUSED, 0.0),
    };
    ResponseWire {
        header: h,
        response: resp,
        hunter,
        bid,
    }
}

/// `Ok(None)`: the gatherer refused the request.
/// The reply to a request taken but not answered to the hunter ([`response::NOTHING`]).
pub fn nothing_to_wire(h: Header, hunter: u32) -> ResponseWire {
    ResponseWire {
        header: h,
        response: response::NOTHING,
        hunter,
        bid: 0.0,
    }
}

/// Decode a response: `None` when the gatherer refused the request or has nothing to say
/// (tell them apart by `w.response`).
pub fn response_from_wire(w: &ResponseWire) -> Result<Option<GathererResponse>, ProtoError> {
    Ok(match w.response {
        response::ACCEPT => Some(GathererResponse::Accept),
        response::REJECT => Some(GathererResponse::Reject),
        response::BID => Some(GathererResponse::Bid(share("bid", w.bid)?)),
        response::ACK => Some(GathererResponse::Ack),
        response::COST => Some(GathererResponse::Cost(cost("cost", w.bid)?)),
        response::REFUSED | response::NOTHING => None,
        v => {
            return Err(ProtoError::Field {
                field: "response",
                value: v as u64,
            });
        }
    })
}
