//! The gatherer's negotiation (SPEC sections 5, 6 and 12): its readiness message, its answers
//! to offers, bid requests, awards and regrets, and, on an imperfect network, the commitment to
//! one hunter until their conversation ends (agreement, the last offer rejected, the auction
//! lost, a regret, or the timeout).

use super::{Candidate, Gatherer, Negotiation};
use crate::agents::link::{request_kind, response_kind};
use crate::agents::reasoning;
use crate::ground::comms::{Fate, Kind};
use crate::ground::error::ProtocolError;
use crate::ground::ids::AgentId;
use crate::ground::messages::{Announcement, Claim, GathererResponse, HunterRequest, Readiness};
use crate::ground::params::TaskRoute;

impl Gatherer {
    /// Whether a conversation is still open (imperfect networks); ends it if the hunter has
    /// been silent for the timeout.
    pub(super) fn still_talking(&mut self) -> bool {
        let since = match &self.negotiation {
            Negotiation::AwaitingHunter { since, .. }
            | Negotiation::AwaitingAward { since, .. } => *since,
            _ => return false,
        };
        if self.tick.saturating_sub(since) >= self.link.comms().timeout {
            self.link.tally.timeouts += 1;
            self.negotiation = Negotiation::Idle;
            return false;
        }
        true
    }

    /// Phase 3: the readiness message chosen by `handle_board`, counted. On an imperfect
    /// network its fate is drawn as it is sent: a lost one is only counted (the gatherer does
    /// not know).
    pub fn poll_readiness(&mut self) -> Option<Readiness> {
        let r = self.readiness.take()?;
        if self.link.perfect() {
            self.link.count_sent(Kind::Readiness);
            return Some(r);
        }
        let fate = self
            .link
            .send(AgentId::hunter(r.hunter), Kind::Readiness, self.tile);
        matches!(fate, Fate::Deliver { .. }).then_some(r)
    }

    /// Phase 4: a hunter's request, on a perfect network (every request must fit).
    pub fn handle_request(
        &mut self,
        from: u32,
        req: HunterRequest,
    ) -> Result<GathererResponse, ProtocolError> {
        let wrong = || ProtocolError::WrongRequest { from, got: req };
        let neg = std::mem::replace(&mut self.negotiation, Negotiation::Done);
        let (next, resp) = match (neg, req) {
            (
                Negotiation::AwaitingHunter { c, since },
                HunterRequest::Offer {
                    task,
                    share_gatherer,
                    ..
                },
            ) if c.hunter == from && c.task == task => {
                if !share_gatherer.is_finite() {
                    self.negotiation = Negotiation::AwaitingHunter { c, since };
                    return Err(ProtocolError::BadShare {
                        what: "offer",
                        value: share_gatherer,
                    });
                }
                // On an imperfect network the offer is judged with this tick's plan.
                let c = self.current(c);
                match c {
                    Some(c) if c.interval.contains(share_gatherer) => {
                        self.commit(c, share_gatherer);
                        (Negotiation::Done, GathererResponse::Accept)
                    }
                    Some(c) => (
                        Negotiation::AwaitingHunter {
                            c,
                            since: self.tick,
                        },
                        GathererResponse::Reject,
                    ),
                    // No longer profitable at all: the conversation ends.
                    None => (Negotiation::Done, GathererResponse::Reject),
                }
            }
            (Negotiation::AwaitingHunter { c, .. }, HunterRequest::BidRequest { task })
                if c.hunter == from && c.task == task =>
            {
                // Judged with this tick's plan where it still passes, else as chosen.
                let c = self.current(c.clone()).unwrap_or(c);
                let b = if self.route == TaskRoute::Auction {
                    GathererResponse::Cost(c.marginal)
                } else {
                    GathererResponse::Bid(reasoning::bid(c.interval))
                };
                (
                    Negotiation::AwaitingAward {
                        c,
                        since: self.tick,
                    },
                    b,
                )
            }
            (
                Negotiation::AwaitingAward { c, since },
                HunterRequest::Award {
                    task,
                    share_gatherer,
                },
            ) if c.hunter == from && c.task == task => {
                if !(share_gatherer.is_finite() && (0.0..=1.0).contains(&share_gatherer)) {
                    self.negotiation = Negotiation::AwaitingAward { c, since };
                    return Err(ProtocolError::BadShare {
                        what: "award",
                        value: share_gatherer,
                    });
                }
                self.commit(c, share_gatherer);
                (Negotiation::Done, GathererResponse::Ack)
            }
            (Negotiation::AwaitingAward { c, .. }, HunterRequest::Regret { task })
                if c.hunter == from && c.task == task =>
            {
                (Negotiation::Done, GathererResponse::Ack)
            }
            // On an imperfect network a hunter busy with others regrets late readiness.
            (Negotiation::AwaitingHunter { c, .. }, HunterRequest::Regret { task })
                if c.hunter == from && c.task == task && !self.link.perfect() =>
            {
                (Negotiation::Done, GathererResponse::Ack)
            }
            (neg, _) => {
                self.negotiation = neg;
                return Err(wrong());
            }
        };
        self.negotiation = next;
        Ok(resp)
    }

    /// The candidate as it stands now: on a perfect network (or in the tick it was chosen) as
    /// it was chosen; later, considered again with this tick's plan and tile (none: it no longer
    /// passes ChoosePartner's steps 2-3).
    fn current(&mut self, c: Candidate) -> Option<Candidate> {
        if c.tick == self.tick || self.plan.iter().any(|e| e.task == c.task) {
            return Some(c);
        }
        let a = Announcement {
            hunter: c.hunter,
            task: c.task,
            tile: c.tile,
            cost: 0.0,
            first_posted: 0,
        };
        if self.route == TaskRoute::Auction {
            return self.consider_ssi(&a);
        }
        self.consider(&a)
    }

    /// Phase 4: a hunter's request delivered now, answered; both counted. On a perfect network
    /// the answer of [`Gatherer::handle_request`]. On an imperfect one a request that no longer
    /// fits is late (counted, nothing said), and the answer's fate is drawn as it is sent:
    /// `None` when nothing reaches the hunter. An ack is not a negotiation message and is
    /// always said.
    pub fn answer(
        &mut self,
        from: u32,
        req: HunterRequest,
    ) -> Result<Option<GathererResponse>, ProtocolError> {
        let kind = request_kind(&req);
        if self.link.perfect() {
            let resp = self.handle_request(from, req)?;
            self.link.count_delivered(kind);
            if let Some(k) = response_kind(&resp) {
                self.link.count_sent(k);
            }
            return Ok(Some(resp));
        }
        let resp = match self.handle_request(from, req) {
            Ok(resp) => resp,
            Err(ProtocolError::WrongRequest { .. }) => {
                self.link.tally.kind(kind).late += 1;
                // An award or regret that comes too late still gets its receipt.
                return Ok(matches!(
                    req,
                    HunterRequest::Award { .. } | HunterRequest::Regret { .. }
                )
                .then_some(GathererResponse::Ack));
            }
            Err(e) => return Err(e),
        };
        self.link.tally.kind(kind).delivered += 1;
        let Some(k) = response_kind(&resp) else {
            return Ok(Some(resp));
        };
        let fate = self.link.send(AgentId::hunter(from), k, self.tile);
        Ok(matches!(fate, Fate::Deliver { .. }).then_some(resp))
    }

    /// Agreement: Upsilon gets the task, Gamma <- Gamma'.
    pub(super) fn commit(&mut self, c: Candidate, share: f64) {
        self.plan = c.plan;
        for e in &mut self.plan {
            if e.task == c.task {
                e.share = share;
                e.agreed_odometer = self.odometer;
            }
        }
        if !self.link.perfect() {
            self.claim = Some(Claim {
                hunter: c.hunter,
                task: c.task,
                share_gatherer: share,
            });
        }
    }

    /// Phase 4 is over: a negotiation that did not end in agreement is forgotten (on an
    /// imperfect network only once it has ended).
    pub fn end_negotiation(&mut self) {
        if self.link.perfect() || matches!(self.negotiation, Negotiation::Done) {
            self.negotiation = Negotiation::Idle;
        }
    }
}
