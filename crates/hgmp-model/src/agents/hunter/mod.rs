//! The hunter (SPEC section 3, the paper's Algorithms 1 and 3): explore, take the task the sensor
//! offers, hold it and announce it, negotiate once per tick with the gatherers that chose it, drop
//! it when it is unprofitable or patience runs out.
//!
//! Call order within a tick: `handle_observation` (phase 1); `poll_announce` (phase 2);
//! `handle_share` for every other agent's share and `handle_readiness` (phase 3, in sender order);
//! `begin_negotiation`, then `poll_request` / `handle_response` until `poll_request` gives
//! `None`, then `take_report` (phase 4); `poll_step` (phase 5).

use crate::agents::explore::Explorer;
use crate::agents::link::Link;
use crate::agents::reasoning::Reasoner;
use crate::ground::error::ProtocolError;
use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::{AgentId, TaskId};
use crate::ground::messages::{
    Announcement, Drop, DropReason, HunterRequest, MapShare, NegotiationReport, Observation, Step,
};
use crate::ground::params::{
    AfterFailure, AuctionPrice, OfferOrder, Params, PatienceScope, TaskRoute,
};
use crate::ground::rng::{self, Stream};
use crate::maps::known_map::Discs;
use crate::maps::sharing::Sharing;
use rand::rngs::ChaCha8Rng;
use std::sync::Arc;

/// A task the hunter holds.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Hold {
    task: u32,
    tile: Tile,
    cost: f64,
    taken_tick: u32,
    /// An agreement was reported and the world's word on it is awaited (imperfect networks):
    /// the hunter neither announces nor moves meanwhile.
    agreed: bool,
    /// A negotiation for it ended with no agreement and `board.after_failure = "hide"`: the
    /// hunter keeps it off the board until it drops it.
    hidden: bool,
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
        /// The tick the awaited offer was sent in.
        since: u32,
    },
    /// Collecting sealed bids from `bidders` (ascending); `bids[i]` once answered.
    AwaitingBids {
        bidders: Vec<u32>,
        bids: Vec<Option<f64>>,
        answered: Vec<bool>,
        asked: usize,
        /// The tick the last bid request was sent in.
        since: u32,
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
    /// How its tasks reach a gatherer (the allocator's route).
    route: TaskRoute,
    reasoner: Reasoner,
    patience: u32,
    patience_scope: PatienceScope,
    /// Ticks held of the tasks sold since the last drop (`patience_scope = "hunter"`; 0 else).
    waited: u32,
    after_failure: AfterFailure,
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
    /// Its end of the negotiation network (SPEC section 12).
    link: Link,
    /// Requests sent but not yet due at their gatherer: (delivery tick, order, gatherer, request).
    outbox: Vec<(u32, u32, u32, HunterRequest)>,
    /// Regrets to send for readiness that came too late (imperfect networks).
    regrets: Vec<(u32, TaskId)>,
    sent_order: u32,
    /// The tick of the last observation.
    tick: u32,
}

impl Hunter {
    /// A hunter that shares nothing with others (for tests and tools; hosts use
    /// [`Hunter::hosted`]).
    pub fn new(id: u32, params: &Params, grid: Arc<Grid>, discs: Arc<Discs>) -> Self {
        Hunter::hosted(id, params, grid, discs, &Sharing::new())
    }

    /// A hunter whose explorer shares what its host shares (`sharing`).
    pub fn hosted(
        id: u32,
        params: &Params,
        grid: Arc<Grid>,
        discs: Arc<Discs>,
        sharing: &Sharing,
    ) -> Self {
        Hunter {
            id,
            route: params.route(),
            reasoner: Reasoner::new(
                params.hunter_margins,
                params.reward_hunt,
                params.reward_extra,
            ),
            patience: params.hunter_patience,
            patience_scope: params.hunter_patience_scope,
            waited: 0,
            after_failure: params.board_after_failure,
            offer_order: params.bargain_order,
            price_rule: params.auction_price,
            speed: params.speed_hunter,
            explorer: Explorer::hosted(AgentId::hunter(id), grid, discs, params, sharing),
            rng: rng::stream(params.seed, Stream::Hunter(id)),
            tile: 0,
            odometer: 0.0,
            detect_odometer: 0.0,
            hold: None,
            readiness: Vec::new(),
            negotiation: Negotiation::Idle,
            report: None,
            link: Link::new(AgentId::hunter(id), params),
            outbox: Vec::new(),
            regrets: Vec::new(),
            sent_order: 0,
            tick: 0,
        }
    }

    /// Its end of the negotiation network: this tick's message counts, messages held.
    pub fn link(&self) -> &Link {
        &self.link
    }

    /// Whether phase 4 may have something for this hunter to do although no readiness came in
    /// this tick (imperfect networks): a conversation open, or messages on their way.
    pub fn talking(&self) -> bool {
        !matches!(self.negotiation, Negotiation::Idle)
            || !self.outbox.is_empty()
            || !self.regrets.is_empty()
            || self.link.in_flight() > 0
    }

    /// Messages this hunter sent that have not reached their gatherer yet, and messages on
    /// their way to it.
    pub fn in_flight(&self) -> usize {
        self.outbox.len() + self.link.in_flight()
    }

    pub fn id(&self) -> u32 {
        self.id
    }

    pub fn tile(&self) -> Tile {
        self.tile
    }

    /// The tick of its last observation.
    pub fn tick(&self) -> u32 {
        self.tick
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
        self.tick = obs.tick;
        self.link.begin_tick(obs.tick);
        self.readiness.clear();
        // A conversation may span ticks on an imperfect network; on a perfect one it always
        // ends within the tick.
        if self.link.perfect() || matches!(self.negotiation, Negotiation::Done) {
            self.negotiation = Negotiation::Idle;
            self.report = None;
        }
        for st in &obs.settled {
            match self.hold {
                // A gatherer's claim of the task was booked (`TaskRoute::Claims`).
                Some(h) if h.task == st.task && st.agreed && self.route == TaskRoute::Claims => {
                    self.release(obs.tick);
                }
                Some(h) if h.task == st.task && h.agreed => {
                    if st.agreed {
                        self.release(obs.tick);
                    } else if let Some(h) = self.hold.as_mut() {
                        // Voided: the task stays with this hunter, which announces it again.
                        h.agreed = false;
                    }
                }
                _ => {}
            }
        }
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
                agreed: false,
                hidden: false,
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
        if let Some(h) = self.hold.filter(|h| !h.agreed) {
            let waited = self
                .waited
                .saturating_add(tick.saturating_sub(h.taken_tick));
            // Margins are the paper's scheme's: the other allocators drop only by patience.
            let margins = self.route == TaskRoute::Negotiation;
            let reason = if margins && self.reasoner.interval(h.cost).is_none() {
                Some(DropReason::Unprofitable)
            } else if waited >= self.patience {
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
                    self.waited = 0;
                    if !matches!(self.negotiation, Negotiation::Idle) {
                        // A conversation still open (imperfect networks) is abandoned.
                        self.negotiation = Negotiation::Idle;
                        self.report = None;
                    }
                }
                None if h.hidden => {}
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

    /// The held task is sold and the hunter free in `tick`: with `patience_scope = "hunter"`
    /// the ticks it stood holding it stay on its patience.
    fn release(&mut self, tick: u32) {
        if let Some(h) = self.hold.take()
            && self.patience_scope == PatienceScope::Hunter
        {
            self.waited = self
                .waited
                .saturating_add(tick.saturating_sub(h.taken_tick));
        }
    }

    /// Phase 3: another agent's map share.
    pub fn handle_share(&mut self, share: &MapShare, tick: u32) {
        self.explorer.handle_share(share, tick);
        self.link.note_share(share);
    }

    /// Phase 3: the shares of a tick, in sender order: [`Hunter::handle_share`] for each.
    pub fn handle_shares(&mut self, shares: &[MapShare], tick: u32) {
        self.explorer.handle_shares(shares, tick);
        for share in shares {
            self.link.note_share(share);
        }
    }

    /// Phase 5: a holding hunter stays; a free one heads for the nearest frontier.
    #[must_use]
    pub fn poll_step(&mut self, tick: u32) -> Step {
        let mut step = Step::default();
        self.poll_step_into(tick, &mut step);
        step
    }

    /// [`Hunter::poll_step`] into `step` (overwritten; its buffer reused).
    pub fn poll_step_into(&mut self, tick: u32, step: &mut Step) {
        if self.hold.is_some() || self.route == TaskRoute::Planner {
            // The central planner needs no exploring: its hunters stay where they are.
            step.tiles.clear();
        } else {
            self.explorer
                .steps_into(self.tile, tick, self.speed, &mut step.tiles);
        }
        step.claim = None;
        step.tally = self.link.step_tally();
    }
}

mod auction;
mod talk;

pub use auction::ssi_winner;
