//! Hunters -> gatherers: offers, bid requests, awards and regrets.

use super::*;
use crate::header::Header;
use crate::hunter_to_gatherer::{RequestWire, request};
use hgmp_model::messages::HunterRequest;

pub fn request_to_wire(h: Header, hunter: u32, r: &HunterRequest) -> RequestWire {
    let (req, task, index, share) = match *r {
        HunterRequest::Offer {
            task,
            share_gatherer,
            index,
        } => (request::OFFER, task, index as u32, share_gatherer),
        HunterRequest::BidRequest { task } => (request::BID_REQUEST, task, 0, 0.0),
        HunterRequest::Award {
            task,
            share_gatherer,
        } => (request::AWARD, task, 0, share_gatherer),
        HunterRequest::Regret { task } => (request::REGRET, task, 0, 0.0),
    };
    RequestWire {
        header: h,
        request: req,
        hunter,
        task,
        index,
        share_gatherer: share,
    }
}

pub fn request_from_wire(w: &RequestWire) -> Result<HunterRequest, ProtoError> {
    Ok(match w.request {
        request::OFFER => HunterRequest::Offer {
            task: w.task,
            share_gatherer: share("share_gatherer", w.share_gatherer)?,
            index: u8::try_from(w.index).map_err(|_| ProtoError::Field {
                field: "index",
                value: w.index as u64,
            })?,
        },
        request::BID_REQUEST => HunterRequest::BidRequest { task: w.task },
        request::AWARD => HunterRequest::Award {
            task: w.task,
            share_gatherer: share("share_gatherer", w.share_gatherer)?,
        },
        request::REGRET => HunterRequest::Regret { task: w.task },
        v => {
            return Err(ProtoError::Field {
                field: "request",
                value: v as u64,
            });
        }
    })
}
