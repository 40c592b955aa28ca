//! The hunter (SPEC section 3, the paper's Algorithms 1 and 3): explore, take the task the sensor
//! offers, hold it and announce it, negotiate once per tick with the gatherers that chose it, drop
//! it when it is unprofitable or patience runs out.
//!
//! Call order within a tick: `handle_observation` (phase 1); `poll_announce` (phase 2);
//! `handle_share` for every other agent's share and `handle_readiness` (phase 3, in sender order);
//! `begin_negotiation`, then `poll_request` / `handle_response` until `poll_request` gives
//! `None`, then `take_report` (phase 4); `poll_step` (phase 5).

use crate::error::ProtocolError;
use crate::explore::{Discs, Explorer};
use crate::grid::{Grid, Tile};
use crate::messages::{
    AgentId, Agreement, Announcement, Drop, DropReason, GathererResponse, HunterRequest, MapShare,
    NegotiationKind, NegotiationReport, Observation, Readiness, Step,
};
use crate::params::{AuctionPrice, OfferOrder, Params};
use crate::reasoning::{self, AuctionOutcome, Reasoner};
use crate::rng::{self, Stream};
use rand::RngExt;
use rand::rngs::ChaCha8Rng;
use rand::seq::SliceRandom;
use std::sync::Arc;

/// A task the hunter holds.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Hold {
    task: u32,
    tile: Tile,
    cost: f64,
    taken_tick: u32,
}

/// Where the hunter is in this tick's negotiation, named for what it awaits.
#[derive(Clone, Debug, PartialEq)]
enum Negotiation {
    /// No negotiation this tick (yet).
    Idle,
    /// Bargaining with one gatherer: `offers` in sending order, `next` the one to send.
    AwaitingReply {
        gatherer: u32,
        offers: [f64; 3],
        next: usize,
        awaiting: bool,
    },
    /// Collecting sealed bids from `bidders` (ascending); `bids[i]` once answered.
    AwaitingBids {
        bidders: Vec<u32>,
        bids: Vec<Option<f64>>,
        asked: usize,
    },
    /// Telling the bidders the result: `notices[sent..]` still to send.
    AwaitingAcks {
        notices: Vec<(u32, HunterRequest)>,
        sent: usize,
    },
    /// Finished; the report is ready.
    Done,
}

/// What a hunter says in phase 2.
#[derive(Clone, Debug, PartialEq)]
pub struct AnnounceOut {
    pub share: MapShare,
    pub announcement: Option<Announcement>,
    pub drop: Option<Drop>,
}

/// One hunter's state machine.
#[derive(Debug)]
pub struct Hunter {
    id: u32,
    reasoner: Reasoner,
    patience: u32,
    offer_order: OfferOrder,
    price_rule: AuctionPrice,
    speed: u32,
    explorer: Explorer,
    rng: ChaCha8Rng,
    tile: Tile,
    odometer: f64,
    detect_odometer: f64,
    hold: Option<Hold>,
    readiness: Vec<u32>,
    negotiation: Negotiation,
    report: Option<NegotiationReport>,
}

impl Hunter {
    pub fn new(id: u32, params: &Params, grid: Arc<Grid>, discs: Arc<Discs>) -> Self {
        Hunter {
            id,
            reasoner: Reasoner::new(
                params.hunter_margins,
                params.reward_hunt,
                params.reward_extra,
            ),
            patience: params.hunter_patience,
            offer_order: params.bargain_order,
            price_rule: params.auction_price,
            speed: params.speed_hunter,
            explorer: Explorer::new(AgentId::hunter(id), grid, discs, params),
            rng: rng::stream(params.seed, Stream::Hunter(id)),
            tile: 0,
            odometer: 0.0,
            detect_odometer: 0.0,
            hold: None,
            readiness: Vec::new(),
            negotiation: Negotiation::Idle,
            report: None,
        }
    }

    pub fn id(&self) -> u32 {
        self.id
    }

    pub fn tile(&self) -> Tile {
        self.tile
    }

    /// The task held, if any.
    pub fn held_task(&self) -> Option<u32> {
        self.hold.map(|h| h.task)
    }

    pub fn explorer(&self) -> &Explorer {
        &self.explorer
    }

    /// Phase 1.
    pub fn handle_observation(&mut self, obs: &Observation) -> Result<(), ProtocolError> {
        self.tile = obs.tile;
        self.odometer = obs.odometer;
        self.explorer.sense(obs.tile, obs.tick);
        self.readiness.clear();
        self.negotiation = Negotiation::Idle;
        self.report = None;
        if let Some(s) = obs.offered {
            if self.hold.is_some() {
                return Err(ProtocolError::OfferWhileHolding { task: s.task });
            }
            // The hunting cost is the distance moved since the previous detection.
            let cost = self.odometer - self.detect_odometer;
            self.detect_odometer = self.odometer;
            self.hold = Some(Hold {
                task: s.task,
                tile: s.tile,
                cost,
                taken_tick: obs.tick,
            });
            self.explorer.clear_target();
        }
        Ok(())
    }

    /// Phase 2: the map share, and the announcement or the drop of the held task.
    #[must_use]
    pub fn poll_announce(&mut self, tick: u32) -> AnnounceOut {
        let share = MapShare {
            from: AgentId::hunter(self.id),
            tile: self.tile,
            target: self.explorer.target(),
        };
        let mut out = AnnounceOut {
            share,
            announcement: None,
            drop: None,
        };
        if let Some(h) = self.hold {
            let reason = if self.reasoner.interval(h.cost).is_none() {
                Some(DropReason::Unprofitable)
            } else if tick.saturating_sub(h.taken_tick) >= self.patience {
                Some(DropReason::Patience)
            } else {
                None
            };
            match reason {
                Some(reason) => {
                    out.drop = Some(Drop {
                        hunter: self.id,
                        task: h.task,
                        reason,
                    });
                    self.hold = None;
                }
                None => {
                    out.announcement = Some(Announcement {
                        hunter: self.id,
                        task: h.task,
                        tile: h.tile,
                        cost: h.cost,
                        first_posted: h.taken_tick,
                    });
                }
            }
        }
        out
    }

    /// Phase 3: another agent's map share.
    pub fn handle_share(&mut self, share: &MapShare, tick: u32) {
        self.explorer.handle_share(share, tick);
    }

    /// Phase 3: a gatherer's readiness message (handed over in gatherer order).
    pub fn handle_readiness(&mut self, r: &Readiness) -> Result<(), ProtocolError> {
        match self.hold {
            Some(h) if h.task == r.task && r.hunter == self.id => {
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

    /// Phase 4: start the bargain (one gatherer) or the auction (several), if any gatherer is
    /// ready. Returns whether there is a negotiation.
    pub fn begin_negotiation(&mut self) -> bool {
        let Some(h) = self.hold else { return false };
        if self.readiness.is_empty() {
            return false;
        }
        self.readiness.sort_unstable();
        let Some(interval) = self.reasoner.interval(h.cost) else {
            return false;
        };
        if self.readiness.len() == 1 {
            let mut offers = reasoning::offers(interval);
            if self.offer_order == OfferOrder::Random {
                offers.shuffle(&mut self.rng);
            }
            self.negotiation = Negotiation::AwaitingReply {
                gatherer: self.readiness[0],
                offers,
                next: 0,
                awaiting: false,
            };
            self.report = Some(self.new_report(h, NegotiationKind::Bargain));
        } else {
            let bidders = self.readiness.clone();
            let bids = vec![None; bidders.len()];
            self.negotiation = Negotiation::AwaitingBids {
                bidders,
                bids,
                asked: 0,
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

    /// Phase 4: the next request to send, if any; each must be answered with `handle_response`
    /// (or `handle_silence` when the gatherer does not answer) before the next poll.
    pub fn poll_request(&mut self) -> Option<(u32, HunterRequest)> {
        let task = self.report.as_ref()?.task;
        match &mut self.negotiation {
            Negotiation::AwaitingReply {
                gatherer,
                offers,
                next,
                awaiting,
            } if !*awaiting && *next < 3 => {
                *awaiting = true;
                let index = *next as u8;
                if let Some(r) = self.report.as_mut() {
                    r.offers_sent += 1;
                }
                Some((
                    *gatherer,
                    HunterRequest::Offer {
                        task,
                        share_gatherer: offers[*next],
                        index,
                    },
                ))
            }
            Negotiation::AwaitingBids { bidders, asked, .. } if *asked < bidders.len() => {
                *asked += 1;
                Some((bidders[*asked - 1], HunterRequest::BidRequest { task }))
            }
            Negotiation::AwaitingAcks { notices, sent } if *sent < notices.len() => {
                *sent += 1;
                Some(notices[*sent - 1])
            }
            _ => None,
        }
    }

    /// Phase 4: a gatherer's answer to the last request.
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
                Negotiation::AwaitingReply {
                    gatherer,
                    offers,
                    next,
                    awaiting: true,
                },
                r,
            ) if gatherer == from => match r {
                GathererResponse::Accept => {
                    let share_gatherer = offers[next];
                    self.agree(task, gatherer, share_gatherer, NegotiationKind::Bargain);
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
                        }
                    } else {
                        Negotiation::Done
                    }
                }
                other => {
                    self.negotiation = Negotiation::AwaitingReply {
                        gatherer,
                        offers,
                        next,
                        awaiting: true,
                    };
                    return Err(ProtocolError::WrongResponse {
                        from: AgentId::gatherer(from),
                        got: other,
                    });
                }
            },
            (
                Negotiation::AwaitingBids {
                    bidders,
                    mut bids,
                    asked,
                },
                GathererResponse::Bid(b),
            ) if asked > 0 && bidders[asked - 1] == from => {
                bids[asked - 1] = (b.is_finite() && (0.0..=1.0).contains(&b)).then_some(b);
                if asked == bidders.len() {
                    self.settle_auction(&bidders, &bids)
                } else {
                    Negotiation::AwaitingBids {
                        bidders,
                        bids,
                        asked,
                    }
                }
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

    /// Phase 4: the gatherer of the last request did not answer in time; it takes no part.
    pub fn handle_silence(&mut self, from: u32) {
        let neg = std::mem::replace(&mut self.negotiation, Negotiation::Done);
        self.negotiation = match neg {
            Negotiation::AwaitingBids {
                bidders,
                bids,
                asked,
            } if asked > 0 && bidders[asked - 1] == from => {
                if asked == bidders.len() {
                    self.settle_auction(&bidders, &bids)
                } else {
                    Negotiation::AwaitingBids {
                        bidders,
                        bids,
                        asked,
                    }
                }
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

    fn agree(&mut self, task: u32, gatherer: u32, share_gatherer: f64, kind: NegotiationKind) {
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
        // Agreement: the hunter resumes exploring; its cost counter restarted at the detection.
        self.hold = None;
    }

    /// Phase 4: the report of this tick's negotiation, once it is finished.
    pub fn take_report(&mut self) -> Option<NegotiationReport> {
        if matches!(self.negotiation, Negotiation::Done) {
            self.report.take()
        } else {
            None
        }
    }

    /// Phase 5: a holding hunter stays; a free one heads for the nearest frontier.
    #[must_use]
    pub fn poll_step(&mut self, tick: u32) -> Step {
        if self.hold.is_some() {
            return Step::default();
        }
        Step {
            tiles: self.explorer.steps(self.tile, tick, self.speed),
        }
    }
}
