//! A gatherer's side of negotiation: it answers hunters' requests whenever they come (before
//! every look at the world's phases, and whenever its event wakes it). The functions here are
//! the ones the agent runs, public so that the round-trip benchmark (`benches/roundtrip`)
//! measures this code and not a copy of it.

use crate::error::IpcError;
use crate::timings::Timings;
use hgmp_model::messages::{GathererResponse, HunterRequest};
use hgmp_proto::convert;
use hgmp_proto::gatherer_to_hunter::{self, ResponseWire};
use hgmp_proto::header::Header;
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use hgmp_shm::RrServer;
use iceoryx2::prelude::*;
use tracing::debug;

/// Most requests a gatherer answers before it looks at the world's phases again, so that a
/// flood of requests cannot keep it from them (it comes back while there are more).
pub const REQUEST_BUDGET: u32 = 64;

/// What one call of [`serve_requests`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Served {
    /// Requests taken from the server.
    pub requests: u32,
    /// Of those, the ones refused (answered with no response).
    pub refused: u32,
}

/// What a gatherer's `decide` makes of a request: `Err` refuses it; `Ok(None)` takes it but
/// nothing reaches the hunter (SPEC section 12); `Ok(Some(r))` answers `r`.
pub type Decision = Result<Option<GathererResponse>, ()>;

/// Gatherer `slot`'s answer to `w`: if it is a request of `mission` from someone who
/// `may_ask`, decoded and handed to `decide` (and timed in `timings`). The response on the wire
/// (empty if refused) and whether the request was refused.
pub fn answer_request(
    mission: u64,
    slot: u32,
    w: &RequestWire,
    may_ask: bool,
    decide: impl FnOnce(u32, HunterRequest) -> Decision,
    timings: &Timings,
) -> (ResponseWire, bool) {
    let decision: Decision = if may_ask {
        convert::request_from_wire(w)
            .map_err(|_| ())
            .and_then(|req| {
                timings.handled(request_name(&req), w.header.sent_ns);
                decide(w.hunter, req)
            })
    } else {
        Err(())
    };
    let h = Header::new(
        mission,
        w.header.tick,
        slot,
        gatherer_to_hunter::kind::RESPONSE,
    )
    .sent_at(timings.stamp());
    match decision {
        Ok(Some(resp)) => (convert::response_to_wire(h, w.hunter, Some(&resp)), false),
        Ok(None) => (convert::nothing_to_wire(h, w.hunter), false),
        Err(()) => (convert::response_to_wire(h, w.hunter, None), true),
    }
}

/// Answer every pending request on `server` (at most [`REQUEST_BUDGET`]), as gatherer `slot`
/// of `mission`: a request must be of the mission, and `may_ask(request, node)` says whether
/// the node it came from may speak for the hunter it names; `decide(hunter, request)` answers
/// it, and `wake(hunter)` wakes a hunter that was answered.
pub fn serve_requests(
    server: &RrServer,
    mission: u64,
    slot: u32,
    mut may_ask: impl FnMut(&RequestWire, u128) -> bool,
    mut decide: impl FnMut(u32, HunterRequest) -> Decision,
    mut wake: impl FnMut(u32),
    timings: &Timings,
) -> Result<Served, IpcError> {
    let mut served = Served::default();
    while served.requests < REQUEST_BUDGET
        && let Some(active) = server
            .receive()
            .map_err(|e| IpcError::iox("receiving a request", e))?
    {
        served.requests += 1;
        let w = *active.payload();
        let node = active.header().node_id().value();
        let ok = hgmp_shm::fits(&w.header, mission, hunter_to_gatherer::kind::REQUEST, None)
            && may_ask(&w, node);
        let (wire, refused) = answer_request(mission, slot, &w, ok, &mut decide, timings);
        served.refused += refused as u32;
        // A client that went away (or a flood of them) is no reason for a gatherer to stop.
        if let Err(e) = active.send_copy(wire) {
            debug!("cannot answer a request: {e:?}");
        }
        drop(active);
        if ok {
            wake(w.hunter);
        }
    }
    Ok(served)
}

/// A request's name in the timing report: its kind's.
fn request_name(r: &HunterRequest) -> &'static str {
    hgmp_model::link::request_kind(r).name()
}
