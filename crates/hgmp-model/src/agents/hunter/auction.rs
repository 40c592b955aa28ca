//! The hunter's sealed-bid auction (SPEC section 6, and `ssi`'s lowest-cost round): which
//! answers count as bids, a bidder's silence, the settlement (second- or first-price with the
//! reserve, or the lowest cost), and the award and regrets that end it.

use super::{Hold, Hunter, Negotiation};
use crate::agents::greedy::EVEN_SHARE;
use crate::agents::reasoning::{self, AuctionOutcome};
use crate::ground::messages::{GathererResponse, HunterRequest, NegotiationKind};
use crate::ground::params::TaskRoute;
use rand::RngExt;

/// The winner of a sequential single-item auction: the lowest valid marginal cost, ties to
/// the lower gatherer (bidders are ascending); one bid is enough.
pub fn ssi_winner(bidders: &[u32], costs: &[Option<f64>]) -> Option<u32> {
    let mut best: Option<(f64, u32)> = None;
    for (&g, c) in bidders.iter().zip(costs) {
        if let Some(c) = *c
            && best.is_none_or(|(b, _)| c < b)
        {
            best = Some((c, g));
        }
    }
    best.map(|(_, g)| g)
}

/// Whether `from` is a bidder asked (among the first `asked`) whose bid has not come.
pub(super) fn awaits_bid(bidders: &[u32], answered: &[bool], asked: usize, from: u32) -> bool {
    bidders[..asked]
        .iter()
        .zip(answered)
        .any(|(&g, &a)| g == from && !a)
}

/// A bid as the auction takes it: `None` for an answer that is not the route's kind of bid (a
/// bid in [0, 1] for the scheme's auction, a path cost for `ssi`), `Some(None)` for one whose
/// value is out of its range (kept as a silence).
pub(super) fn bid_of(r: GathererResponse, route: TaskRoute) -> Option<Option<f64>> {
    match r {
        GathererResponse::Bid(b) if route != TaskRoute::Auction => {
            Some((b.is_finite() && (0.0..=1.0).contains(&b)).then_some(b))
        }
        GathererResponse::Cost(c) if route == TaskRoute::Auction => {
            Some((c.is_finite() && c >= 0.0).then_some(c))
        }
        _ => None,
    }
}

impl Hunter {
    /// The auction once a bid (or a silence) came: settled when every bidder answered.
    pub(super) fn after_bid(
        &mut self,
        bidders: Vec<u32>,
        bids: Vec<Option<f64>>,
        answered: Vec<bool>,
        asked: usize,
        since: u32,
    ) -> Negotiation {
        if asked == bidders.len() && answered.iter().all(|&a| a) {
            self.settle_auction(&bidders, &bids)
        } else {
            Negotiation::AwaitingBids {
                bidders,
                bids,
                answered,
                asked,
                since,
            }
        }
    }

    /// Phase 4: gatherer `from` will not answer (it could not be reached, or gave a wrong
    /// answer, or, on an imperfect network, its bid is overdue); it takes no further part.
    pub fn handle_silence(&mut self, from: u32) {
        let neg = std::mem::replace(&mut self.negotiation, Negotiation::Done);
        self.negotiation = match neg {
            Negotiation::AwaitingBids {
                bidders,
                bids,
                mut answered,
                asked,
                since,
            } if awaits_bid(&bidders, &answered, asked, from) => {
                if let Some(i) = bidders.iter().position(|&g| g == from) {
                    answered[i] = true;
                }
                self.after_bid(bidders, bids, answered, asked, since)
            }
            Negotiation::AwaitingAcks { notices, sent } if sent < notices.len() => {
                Negotiation::AwaitingAcks { notices, sent }
            }
            // A silent bargaining partner, or a silent winner's ack: the bargain ends, the
            // award stands as the world was told.
            _ => Negotiation::Done,
        };
    }

    fn settle_auction(&mut self, bidders: &[u32], bids: &[Option<f64>]) -> Negotiation {
        let Some(h) = self.hold else {
            return Negotiation::Done;
        };
        if self.route == TaskRoute::Auction {
            let winner = ssi_winner(bidders, bids).map(|g| (g, EVEN_SHARE));
            return self.notify(h, bidders, winner);
        }
        let valid: Vec<(u32, f64)> = bidders
            .iter()
            .zip(bids)
            .filter_map(|(&g, b)| b.map(|b| (g, b)))
            .collect();
        let mut winner = None;
        if valid.len() >= 2 {
            let values: Vec<f64> = valid.iter().map(|v| v.1).collect();
            let reserve = self
                .reasoner
                .interval(h.cost)
                .map_or(f64::INFINITY, |i| i.low);
            let rng = &mut self.rng;
            let outcome = reasoning::resolve_auction(&values, self.price_rule, reserve, |n| {
                rng.random_range(0..n)
            });
            if let AuctionOutcome::Sold { winner: w, price } = outcome {
                winner = Some((valid[w].0, 1.0 - price));
            }
        }
        self.notify(h, bidders, winner)
    }

    /// The auction's end: the agreement with the winner (if any), then an award or a regret
    /// to each bidder.
    fn notify(&mut self, h: Hold, bidders: &[u32], winner: Option<(u32, f64)>) -> Negotiation {
        if let Some((g, share_gatherer)) = winner {
            self.agree(h.task, g, share_gatherer, NegotiationKind::Auction);
        }
        let notices: Vec<(u32, HunterRequest)> = bidders
            .iter()
            .map(|&g| match winner {
                Some((w, share_gatherer)) if w == g => (
                    g,
                    HunterRequest::Award {
                        task: h.task,
                        share_gatherer,
                    },
                ),
                _ => (g, HunterRequest::Regret { task: h.task }),
            })
            .collect();
        Negotiation::AwaitingAcks { notices, sent: 0 }
    }
}
