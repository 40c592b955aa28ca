//! The hunter's negotiation (SPEC sections 5 and 12): readiness, the bargain or the auction,
//! and, on an imperfect network, the conversation that spans ticks (messages held until due,
//! timeouts, regrets for late readiness, the world's word on an agreement).
//!
//! On a perfect network every exchange of phase 4 ends within the phase, exactly as sections
//! 5-7 describe; the extra states and counts only come into play otherwise.

use super::auction::{awaits_bid, bid_of};
use super::{Hold, Hunter, Negotiation};
use crate::agents::link::{ToHunter, request_kind, response_kind};
use crate::agents::reasoning::{self, ProfitInterval};
use crate::ground::comms::{Fate, Kind};
use crate::ground::error::ProtocolError;
use crate::ground::ids::AgentId;
use crate::ground::messages::{
    Agreement, GathererResponse, HunterRequest, NegotiationKind, NegotiationReport, Readiness,
};
use crate::ground::params::{AfterFailure, OfferOrder, TaskRoute};
use rand::seq::SliceRandom;

impl Hunter {
    /// Phase 3: a gatherer's readiness message (handed over in gatherer order).
    pub fn handle_readiness(&mut self, r: &Readiness) -> Result<(), ProtocolError> {
        match self.hold {
            Some(h) if h.task == r.task && r.hunter == self.id && !h.agreed && !h.hidden => {
                if self.readiness.contains(&r.gatherer) {
                    return Err(ProtocolError::Duplicate {
                        from: AgentId::gatherer(r.gatherer),
                    });
                }
                self.readiness.push(r.gatherer);
                Ok(())
            }
            _ => Err(ProtocolError::NotHolding { task: r.task }),
        }
    }

    /// Phase 4: a message from gatherer `from`, sent in tick `sent`, has reached this hunter's
    /// process. On a perfect network it is delivered at once (the result of
    /// [`Hunter::deliver`]); on an imperfect one it is held until its delivery tick, and an ack,
    /// which is not a negotiation message and ends nothing there, is dropped.
    pub fn receive(&mut self, from: u32, sent: u32, msg: ToHunter) -> Result<(), ProtocolError> {
        if self.link.perfect() {
            return self.deliver(from, msg);
        }
        if !matches!(msg, ToHunter::Response(GathererResponse::Ack)) {
            self.link.hold(from, sent, msg);
        }
        Ok(())
    }

    /// Phase 4: the next message due now, taken out of the held ones.
    pub fn take_due(&mut self) -> Option<(u32, ToHunter)> {
        self.link.take_due(self.tick)
    }

    /// Phase 4: a due message is delivered. On a perfect network a message that does not fit
    /// is a protocol error (and a response that does not fit ends that gatherer's part); on an
    /// imperfect one it is late: counted, and readiness gets a regret.
    pub fn deliver(&mut self, from: u32, msg: ToHunter) -> Result<(), ProtocolError> {
        if self.link.perfect() {
            return match msg {
                ToHunter::Readiness(r) => {
                    self.handle_readiness(&r)?;
                    self.link.count_delivered(Kind::Readiness);
                    Ok(())
                }
                ToHunter::Response(resp) => {
                    let kind = response_kind(&resp);
                    let r = self.handle_response(from, resp);
                    match (&r, kind) {
                        (Err(_), _) => self.handle_silence(from),
                        (Ok(()), Some(k)) => self.link.count_delivered(k),
                        (Ok(()), None) => {}
                    }
                    r
                }
            };
        }
        match msg {
            ToHunter::Readiness(r) => {
                let idle = matches!(self.negotiation, Negotiation::Idle);
                if idle && self.handle_readiness(&r).is_ok() {
                    self.link.tally.kind(Kind::Readiness).delivered += 1;
                } else {
                    self.link.tally.kind(Kind::Readiness).late += 1;
                    if r.hunter == self.id {
                        self.regrets.push((r.gatherer, r.task));
                    }
                }
            }
            ToHunter::Response(resp) => {
                let kind = response_kind(&resp).unwrap_or(Kind::Reply);
                if self.awaits(from, &resp) && self.handle_response(from, resp).is_ok() {
                    self.link.tally.kind(kind).delivered += 1;
                } else {
                    self.link.tally.kind(kind).late += 1;
                }
            }
        }
        Ok(())
    }

    /// Whether `resp` from `from` is an answer this hunter still waits for.
    fn awaits(&self, from: u32, resp: &GathererResponse) -> bool {
        match (&self.negotiation, resp) {
            (
                Negotiation::AwaitingReply {
                    gatherer,
                    awaiting: true,
                    ..
                },
                GathererResponse::Accept | GathererResponse::Reject,
            ) => *gatherer == from,
            (
                Negotiation::AwaitingBids {
                    bidders,
                    answered,
                    asked,
                    ..
                },
                GathererResponse::Bid(_) | GathererResponse::Cost(_),
            ) => awaits_bid(bidders, answered, *asked, from),
            _ => false,
        }
    }

    /// Phase 4, after each round of deliveries: start the bargain or the auction with the
    /// readiness delivered now, and (imperfect networks) give up on replies that are overdue.
    pub fn act(&mut self) {
        if matches!(self.negotiation, Negotiation::Idle) && !self.readiness.is_empty() {
            self.begin_negotiation();
            self.readiness.clear();
        }
        if self.link.perfect() {
            return;
        }
        let (tick, timeout) = (self.tick, self.link.comms().timeout);
        let overdue = |since: u32| tick.saturating_sub(since) >= timeout;
        match &self.negotiation {
            Negotiation::AwaitingReply {
                gatherer,
                awaiting: true,
                since,
                next,
                ..
            } if overdue(*since) => {
                // A missing reply is a rejection.
                let (g, last) = (*gatherer, *next == 2);
                let _ = self.handle_response(g, GathererResponse::Reject);
                if last {
                    self.link.tally.timeouts += 1;
                }
            }
            Negotiation::AwaitingBids {
                bidders,
                answered,
                asked,
                since,
                ..
            } if *asked == bidders.len() && overdue(*since) => {
                // A missing bid is no bid.
                let missing: Vec<u32> = bidders
                    .iter()
                    .zip(answered)
                    .filter(|(_, a)| !**a)
                    .map(|(&g, _)| g)
                    .collect();
                for g in missing {
                    self.handle_silence(g);
                }
                self.link.tally.timeouts += 1;
            }
            _ => {}
        }
    }

    /// Phase 4: start the bargain (one gatherer) or the auction (several), if any gatherer is
    /// ready. Returns whether there is a negotiation.
    pub fn begin_negotiation(&mut self) -> bool {
        let Some(h) = self.hold else { return false };
        if self.readiness.is_empty() || h.agreed {
            return false;
        }
        self.readiness.sort_unstable();
        let ssi = self.route == TaskRoute::Auction;
        let interval = match self.reasoner.interval(h.cost) {
            Some(i) => i,
            // The sequential single-item auction has no margins.
            None if ssi => ProfitInterval { low: 0.0, up: 1.0 },
            None => return false,
        };
        if self.readiness.len() == 1 && !ssi {
            let mut offers = reasoning::offers(interval);
            if self.offer_order == OfferOrder::Random {
                offers.shuffle(&mut self.rng);
            }
            self.negotiation = Negotiation::AwaitingReply {
                gatherer: self.readiness[0],
                offers,
                next: 0,
                awaiting: false,
                since: self.tick,
            };
            self.report = Some(self.new_report(h, NegotiationKind::Bargain));
        } else {
            let bidders = self.readiness.clone();
            let n = bidders.len();
            self.negotiation = Negotiation::AwaitingBids {
                bidders,
                bids: vec![None; n],
                answered: vec![false; n],
                asked: 0,
                since: self.tick,
            };
            self.report = Some(self.new_report(h, NegotiationKind::Auction));
        }
        true
    }

    fn new_report(&self, h: Hold, kind: NegotiationKind) -> NegotiationReport {
        NegotiationReport {
            hunter: self.id,
            task: h.task,
            kind,
            participants: self.readiness.clone(),
            offers_sent: 0,
            offers_rejected: 0,
            agreement: None,
        }
    }

    /// Phase 4: the next request to send now, if any. On a perfect network each must be
    /// answered with `handle_response` (or `handle_silence`) before the next poll. On an
    /// imperfect one a request's fate is drawn as it is sent: lost ones are only counted,
    /// delayed ones wait here until they are due at their gatherer.
    pub fn poll_request(&mut self) -> Option<(u32, HunterRequest)> {
        if self.link.perfect() {
            let next = self.next_request();
            if let Some((_, req)) = &next {
                self.link.count_sent(request_kind(req));
            }
            return next;
        }
        let tick = self.tick;
        loop {
            if let Some(i) = (0..self.outbox.len())
                .filter(|&i| self.outbox[i].0 <= tick)
                .min_by_key(|&i| (self.outbox[i].0, self.outbox[i].1))
            {
                let (_, _, g, req) = self.outbox.swap_remove(i);
                return Some((g, req));
            }
            let (g, req) = match self.regrets.pop() {
                Some((g, task)) => (g, HunterRequest::Regret { task }),
                None => self.next_request()?,
            };
            match self
                .link
                .send(AgentId::gatherer(g), request_kind(&req), self.tile)
            {
                Fate::Deliver { at } if at <= tick => return Some((g, req)),
                Fate::Deliver { at } => {
                    self.outbox.push((at, self.sent_order, g, req));
                    self.sent_order = self.sent_order.wrapping_add(1);
                }
                Fate::Lost | Fate::OutOfRange => {}
            }
        }
    }

    /// The next request of the bargain or the auction.
    fn next_request(&mut self) -> Option<(u32, HunterRequest)> {
        let task = self.report.as_ref()?.task;
        let (tick, perfect) = (self.tick, self.link.perfect());
        match &mut self.negotiation {
            Negotiation::AwaitingReply {
                gatherer,
                offers,
                next,
                awaiting,
                since,
            } if !*awaiting && *next < 3 => {
                *awaiting = true;
                *since = tick;
                let index = *next as u8;
                let request = (
                    *gatherer,
                    HunterRequest::Offer {
                        task,
                        share_gatherer: offers[*next],
                        index,
                    },
                );
                if let Some(r) = self.report.as_mut() {
                    r.offers_sent += 1;
                }
                Some(request)
            }
            Negotiation::AwaitingBids {
                bidders,
                asked,
                since,
                ..
            } if *asked < bidders.len() => {
                *asked += 1;
                *since = tick;
                Some((bidders[*asked - 1], HunterRequest::BidRequest { task }))
            }
            Negotiation::AwaitingAcks { notices, sent } if *sent < notices.len() => {
                *sent += 1;
                let notice = notices[*sent - 1];
                if !perfect && *sent == notices.len() {
                    // Awards and regrets are not answered on an imperfect network.
                    self.negotiation = Negotiation::Done;
                }
                Some(notice)
            }
            _ => None,
        }
    }

    /// Phase 4: a gatherer's answer to a request.
    pub fn handle_response(
        &mut self,
        from: u32,
        resp: GathererResponse,
    ) -> Result<(), ProtocolError> {
        let Some(task) = self.report.as_ref().map(|r| r.task) else {
            return Err(ProtocolError::Unexpected {
                from: AgentId::gatherer(from),
            });
        };
        let neg = std::mem::replace(&mut self.negotiation, Negotiation::Done);
        self.negotiation = match (neg, resp) {
            (
                neg @ Negotiation::AwaitingReply {
                    gatherer,
                    awaiting: true,
                    ..
                },
                r,
            ) if gatherer == from => self.on_reply(task, neg, r)?,
            (
                Negotiation::AwaitingBids {
                    bidders,
                    mut bids,
                    mut answered,
                    asked,
                    since,
                },
                r,
            ) if awaits_bid(&bidders, &answered, asked, from)
                && bid_of(r, self.route).is_some() =>
            {
                let i = bidders.iter().position(|&g| g == from).unwrap_or(0);
                bids[i] = bid_of(r, self.route).flatten();
                answered[i] = true;
                self.after_bid(bidders, bids, answered, asked, since)
            }
            (Negotiation::AwaitingAcks { notices, sent }, GathererResponse::Ack)
                if sent > 0 && notices[sent - 1].0 == from =>
            {
                if sent == notices.len() {
                    Negotiation::Done
                } else {
                    Negotiation::AwaitingAcks { notices, sent }
                }
            }
            (neg, other) => {
                self.negotiation = neg;
                return Err(ProtocolError::WrongResponse {
                    from: AgentId::gatherer(from),
                    got: other,
                });
            }
        };
        Ok(())
    }

    /// The awaited gatherer's reply to an offer of the bargain (`neg`): agreed on Accept, the
    /// next offer (or the end of the bargain after three) on Reject; any other answer is
    /// refused and the offer still awaits its reply.
    fn on_reply(
        &mut self,
        task: u32,
        neg: Negotiation,
        r: GathererResponse,
    ) -> Result<Negotiation, ProtocolError> {
        let Negotiation::AwaitingReply {
            gatherer,
            offers,
            next,
            since,
            ..
        } = neg
        else {
            return Ok(neg);
        };
        Ok(match r {
            GathererResponse::Accept => {
                self.agree(task, gatherer, offers[next], NegotiationKind::Bargain);
                Negotiation::Done
            }
            GathererResponse::Reject => {
                if let Some(rep) = self.report.as_mut() {
                    rep.offers_rejected += 1;
                }
                if next + 1 < 3 {
                    Negotiation::AwaitingReply {
                        gatherer,
                        offers,
                        next: next + 1,
                        awaiting: false,
                        since,
                    }
                } else {
                    Negotiation::Done
                }
            }
            other => {
                self.negotiation = neg;
                return Err(ProtocolError::WrongResponse {
                    from: AgentId::gatherer(gatherer),
                    got: other,
                });
            }
        })
    }

    pub(super) fn agree(
        &mut self,
        task: u32,
        gatherer: u32,
        share_gatherer: f64,
        kind: NegotiationKind,
    ) {
        let agreement = Agreement {
            hunter: self.id,
            gatherer,
            task,
            share_hunter: 1.0 - share_gatherer,
            share_gatherer,
            kind,
        };
        if let Some(r) = self.report.as_mut() {
            r.agreement = Some(agreement);
        }
        if self.link.perfect() {
            // Agreement: the hunter resumes exploring; its cost counter restarted at the
            // detection.
            self.release(self.tick);
        } else if let Some(h) = self.hold.as_mut() {
            // The world is the notary: the hunter waits for its word (next observation).
            h.agreed = true;
        }
    }

    /// Phase 4: the report of this tick's negotiation, once it is finished. One that ended with
    /// no agreement takes the task off the board with `board.after_failure = "hide"`.
    pub fn take_report(&mut self) -> Option<NegotiationReport> {
        if !matches!(self.negotiation, Negotiation::Done) {
            return None;
        }
        let report = self.report.take()?;
        if report.agreement.is_none()
            && self.after_failure == AfterFailure::Hide
            && let Some(h) = self.hold.as_mut().filter(|h| h.task == report.task)
        {
            h.hidden = true;
        }
        Some(report)
    }
}
