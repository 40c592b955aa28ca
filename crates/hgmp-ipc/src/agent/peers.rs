//! A hunter's side of negotiation: `host::negotiate` asks gatherers through [`IpcPeers`], one
//! request over request/response at a time, each with a deadline. [`request_over`] is the one
//! exchange, public so that the round-trip benchmark (`benches/roundtrip`) measures it. A
//! gatherer that leaves a request unanswered is asked nothing more that tick, so what it answered
//! is "the first k requests", which the world can record and a re-simulation play again.

use super::phases::Nodes;
use super::ports::{GathererLink, HunterPorts, Opener};
use crate::timings::Timings;
use hgmp_engine::host::{Peers, Reply};
use hgmp_model::messages::{AgentId, GathererResponse, HunterRequest};
use hgmp_proto::convert;
use hgmp_proto::gatherer_to_hunter::{self, ResponseWire};
use hgmp_proto::header::Header;
use hgmp_proto::hunter_to_gatherer;
use hgmp_shm::{S, Waiter};
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use tracing::warn;

/// What came of one request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Answer {
    /// The gatherer's response (none: it refused the request).
    Response(Option<GathererResponse>),
    /// The gatherer took the request, but nothing reaches the hunter (SPEC section 12).
    Nothing,
    /// A reply that was not a response of this tick to this hunter, or did not decode.
    Refused,
    /// No reply: the request could not be sent, the gatherer's client port failed, or its
    /// process is gone.
    Unanswered,
    /// No reply before the deadline.
    Late,
}

/// The reply `w` to a request sent with `request` (the request's header) for hunter
/// `from_hunter`: a response of that mission and tick to that hunter, decoded.
pub fn read_response(w: &ResponseWire, request: &Header, from_hunter: u32) -> Answer {
    let kind = gatherer_to_hunter::kind::RESPONSE;
    let ok = hgmp_shm::fits(&w.header, request.mission, kind, Some(request.tick))
        && w.hunter == from_hunter;
    match convert::response_from_wire(w) {
        Ok(None) if ok && w.response == gatherer_to_hunter::response::NOTHING => Answer::Nothing,
        Ok(resp) if ok => Answer::Response(resp),
        _ => Answer::Refused,
    }
}

/// Send `req` (with `header`) for hunter `from_hunter` over `link` and wait for the response of
/// tick `header.tick`: poll for up to `spin`, then wait at the hunter's own door (the gatherer
/// rings it) until `deadline` has passed, or the gatherer's process is gone
/// ([`GathererLink::gone`], looked at every sixteenth of the deadline, [`GONE_CHECK_MIN`] to
/// [`GONE_CHECK_MAX`]). What came, and the send time in
/// the reply's header (0: no reply, or not timed).
pub fn request_over(
    link: &GathererLink,
    waiter: &mut Waiter,
    header: Header,
    from_hunter: u32,
    req: &HunterRequest,
    deadline: Duration,
    spin: Duration,
) -> (Answer, u64) {
    let Ok(pending) = link
        .client
        .send_copy(convert::request_to_wire(header, from_hunter, req))
    else {
        return (Answer::Unanswered, 0);
    };
    link.bell.ring();
    let start = Instant::now();
    let end = start + deadline;
    // Until when to poll before sleeping (`Waiter::poll_window`); decided at the first miss.
    let mut poll: Option<Option<Instant>> = None;
    // A sixteenth of the deadline (5 to 200 ms): a reply slow on a loaded machine neither
    // wakes the hunter often nor makes it look the gatherer's process up (a listing of the
    // mission's nodes), and a dead gatherer is still seen far within the phase's deadline.
    let every = (deadline / 16).clamp(GONE_CHECK_MIN, GONE_CHECK_MAX);
    let mut next_check = start + every;
    loop {
        match pending.receive() {
            Ok(Some(r)) => {
                let w = r.payload();
                return (read_response(w, &header, from_hunter), w.header.sent_ns);
            }
            Ok(None) => {}
            Err(_) => return (Answer::Unanswered, 0),
        }
        let now = Instant::now();
        if now - start < spin {
            std::hint::spin_loop();
            continue;
        }
        if now >= end {
            return (Answer::Late, 0);
        }
        if now >= next_check {
            // A dead gatherer answers nothing: stop now rather than at the deadline, so that the
            // hunter's report of this phase still comes in time.
            if link.gone() {
                return (Answer::Unanswered, 0);
            }
            next_check = now + every;
        }
        match *poll.get_or_insert_with(|| waiter.poll_window()) {
            Some(until) if now < until => {
                std::thread::yield_now();
                continue;
            }
            Some(_) => {
                waiter.poll_missed();
                poll = Some(None);
            }
            None => {}
        }
        waiter.wait((end - now).min(next_check.saturating_duration_since(now)));
    }
}

/// The shortest and the longest time between a waiting hunter's looks at whether the gatherer's
/// process is gone (a read of its `/proc` entry): a sixteenth of the reply's deadline.
pub const GONE_CHECK_MIN: Duration = Duration::from_millis(5);
pub const GONE_CHECK_MAX: Duration = Duration::from_millis(200);

/// A hunter's requests to gatherers over request/response, each with a deadline.
pub(super) struct IpcPeers<'a> {
    pub(crate) mission: u64,
    pub(crate) slot: u32,
    pub(crate) tick: u32,
    pub(crate) ports: &'a mut HunterPorts,
    pub(crate) node: &'a Node<S>,
    /// The node each slot joined from (a gatherer's process is watched while waiting).
    pub(crate) nodes: &'a Nodes,
    pub(crate) opener: &'a Opener,
    pub(crate) waiter: &'a mut Waiter,
    pub(crate) deadline: Duration,
    pub(crate) timings: &'a Timings,
    pub(crate) refused: u32,
    /// Requests that got no answer (the gatherer could not be reached, or was too slow).
    pub(crate) unanswered: u32,
    /// By gatherer index: absent or lost in this tick's observation (asked nothing: the
    /// in-process engine's peers give no answer for them either), or fallen silent this tick.
    pub(crate) away: Vec<bool>,
    /// This tick's answered requests, per gatherer asked: (gatherer, requests answered).
    pub(crate) answered: Vec<(u32, u32)>,
    /// The gatherers that fell silent this tick, in that order: (gatherer, requests it
    /// answered before).
    pub(crate) silent: Vec<(u32, u32)>,
}

impl IpcPeers<'_> {
    /// `gatherer` answered one more request (whatever the answer said).
    fn note_answer(&mut self, gatherer: u32) {
        match self.answered.iter_mut().find(|(g, _)| *g == gatherer) {
            Some((_, n)) => *n += 1,
            None => self.answered.push((gatherer, 1)),
        }
    }

    /// A request to `gatherer` went unanswered: it is asked nothing more this tick (what a
    /// process that died mid-negotiation answered is then the first of each hunter's).
    fn fall_silent(&mut self, gatherer: u32) -> Reply {
        self.unanswered += 1;
        let before = self
            .answered
            .iter()
            .find(|(g, _)| *g == gatherer)
            .map_or(0, |(_, n)| *n);
        self.silent.push((gatherer, before));
        let g = gatherer as usize;
        if self.away.len() <= g {
            self.away.resize(g + 1, false);
        }
        self.away[g] = true;
        Reply::NoAnswer
    }
}

impl Peers for IpcPeers<'_> {
    fn request(&mut self, gatherer: u32, from_hunter: u32, req: HunterRequest) -> Reply {
        if self.away.get(gatherer as usize).copied().unwrap_or(false) {
            return Reply::NoAnswer;
        }
        let slot = self.opener.params.slot_of(AgentId::gatherer(gatherer));
        let joined_from = slot.map_or(0, |s| self.nodes.of(s));
        let link = match self
            .ports
            .watched_link(self.node, self.opener, gatherer, joined_from)
        {
            Ok(l) => l,
            Err(e) => {
                warn!(gatherer, "cannot reach the gatherer: {e}");
                return self.fall_silent(gatherer);
            }
        };
        let h = Header::new(
            self.mission,
            self.tick,
            self.slot,
            hunter_to_gatherer::kind::REQUEST,
        )
        .sent_at(self.timings.stamp());
        let (answer, sent_ns) = request_over(
            link,
            self.waiter,
            h,
            from_hunter,
            &req,
            self.deadline,
            Duration::ZERO,
        );
        if let Answer::Response(Some(resp)) = &answer {
            self.timings.handled(response_name(resp), sent_ns);
            if h.sent_ns != 0 {
                let rtt = crate::timings::now_ns().saturating_sub(h.sent_ns);
                self.timings.record("message/round_trip", rtt);
            }
        }
        match answer {
            Answer::Unanswered => return self.fall_silent(gatherer),
            Answer::Late => {
                warn!(gatherer, tick = self.tick, "no answer before the deadline");
                return self.fall_silent(gatherer);
            }
            _ => self.note_answer(gatherer),
        }
        match answer {
            Answer::Response(Some(r)) => Reply::Said(r),
            Answer::Nothing => Reply::Nothing,
            Answer::Refused => {
                self.refused += 1;
                Reply::NoAnswer
            }
            Answer::Response(None) | Answer::Unanswered | Answer::Late => Reply::NoAnswer,
        }
    }
}

/// A response's name in the timing report: its kind's (an ack is none of SPEC section 12's).
fn response_name(r: &GathererResponse) -> &'static str {
    hgmp_model::link::response_kind(r).map_or("ack", |k| k.name())
}
