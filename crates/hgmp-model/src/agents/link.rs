//! One agent's end of the negotiation network (SPEC section 12): it numbers the agent's messages
//! in each tick, draws their fate with [`Comms::fate`], counts them, knows where the other
//! agents stood this tick (from their map shares), and holds the messages that are on their way
//! to this agent until their delivery tick. Hunters and gatherers each own one.

use crate::ground::comms::{Comms, Fate, Kind, Send, Tally};
use crate::ground::grid::Tile;
use crate::ground::ids::{AgentId, Role};
use crate::ground::messages::{GathererResponse, HunterRequest, MapShare, Readiness};
use crate::ground::params::Params;

/// A message on its way to a hunter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ToHunter {
    Readiness(Readiness),
    Response(GathererResponse),
}

/// A message held until its delivery tick.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Held {
    at: u32,
    sent: u32,
    from: u32,
    order: u32,
    msg: ToHunter,
}

/// See the module doc.
#[derive(Clone, Debug)]
pub struct Link {
    me: AgentId,
    comms: Comms,
    seed: u64,
    width: u32,
    tick: u32,
    seq: u32,
    hunters: Vec<Option<Tile>>,
    gatherers: Vec<Option<Tile>>,
    held: Vec<Held>,
    order: u32,
    /// This tick's counts (reset when the tick begins).
    pub tally: Tally,
    /// This tick's messages sent, in sending order (for observers: the replay's drawing).
    sent: Vec<Sent>,
}

/// A message an agent sent, and its fate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sent {
    pub from: AgentId,
    pub to: AgentId,
    pub kind: Kind,
    pub tick: u32,
    pub fate: Fate,
}

impl Link {
    pub fn new(me: AgentId, params: &Params) -> Self {
        Link {
            me,
            comms: params.comms,
            seed: params.seed,
            width: params.grid_width,
            tick: 0,
            seq: 0,
            hunters: vec![None; params.hunters as usize],
            gatherers: vec![None; params.gatherers as usize],
            held: Vec::new(),
            order: 0,
            tally: Tally::default(),
            sent: Vec::new(),
        }
    }

    pub fn comms(&self) -> &Comms {
        &self.comms
    }

    /// True with the defaults: every message arrives in the phase it is sent in.
    pub fn perfect(&self) -> bool {
        self.comms.is_perfect()
    }

    /// A new tick: message numbers and counts start again.
    pub fn begin_tick(&mut self, tick: u32) {
        self.tick = tick;
        self.seq = 0;
        self.tally = Tally::default();
        self.sent.clear();
    }

    /// The messages this agent sent in this tick, with their fates (empty on a perfect
    /// network, where nothing is drawn).
    pub fn sent(&self) -> &[Sent] {
        &self.sent
    }

    /// This tick's counts for the step message (none when nothing was counted).
    pub fn step_tally(&self) -> Option<Box<Tally>> {
        (self.tally != Tally::default()).then(|| Box::new(self.tally))
    }

    /// A message of `kind` sent on a perfect network: counted, no fate drawn (it arrives in
    /// the phase it is sent in, and the replay draws nothing).
    pub fn count_sent(&mut self, kind: Kind) {
        self.tally.kind(kind).sent += 1;
    }

    /// A message of `kind` reached this agent while it waited for it.
    pub fn count_delivered(&mut self, kind: Kind) {
        self.tally.kind(kind).delivered += 1;
    }

    /// Where another agent stood this tick (its map share).
    pub fn note_share(&mut self, share: &MapShare) {
        if self.comms.range.is_none() {
            return;
        }
        let tiles = match share.from.role {
            Role::Hunter => &mut self.hunters,
            Role::Gatherer => &mut self.gatherers,
            Role::Generalist => return,
        };
        if let Some(t) = tiles.get_mut(share.from.index as usize) {
            *t = Some(share.tile);
        }
    }

    /// Where `a` stood this tick, if its share said.
    pub fn tile_of(&self, a: AgentId) -> Option<Tile> {
        let tiles = match a.role {
            Role::Hunter => &self.hunters,
            Role::Gatherer => &self.gatherers,
            Role::Generalist => return None,
        };
        tiles.get(a.index as usize).copied().flatten()
    }

    /// Whether an agent standing on `tile` is within range of `other` (unknown: yes).
    pub fn reaches(&self, tile: Tile, other: AgentId) -> bool {
        self.tile_of(other)
            .is_none_or(|t| self.comms.in_range(self.width, tile, t))
    }

    /// Send a message of `kind` to `to` from `my_tile`: its number, its fate, counted.
    pub fn send(&mut self, to: AgentId, kind: Kind, my_tile: Tile) -> Fate {
        let fate = self.comms.fate(
            self.seed,
            self.tick,
            Send {
                from: self.me,
                to,
                seq: self.seq,
                from_tile: Some(my_tile),
                to_tile: self.tile_of(to),
            },
            self.width,
        );
        self.seq += 1;
        self.tally.sent(kind, fate);
        self.sent.push(Sent {
            from: self.me,
            to,
            kind,
            tick: self.tick,
            fate,
        });
        fate
    }

    /// Hold a message to this agent, sent by gatherer `from` in tick `sent`, until it is due.
    pub fn hold(&mut self, from: u32, sent: u32, msg: ToHunter) {
        let at = sent.saturating_add(self.comms.latency_to(self.me.role));
        self.held.push(Held {
            at,
            sent,
            from,
            order: self.order,
            msg,
        });
        self.order = self.order.wrapping_add(1);
    }

    /// The next held message due by `tick` (earliest first; then by sending tick, sender, and
    /// arrival), taken out.
    pub fn take_due(&mut self, tick: u32) -> Option<(u32, ToHunter)> {
        let i = (0..self.held.len())
            .filter(|&i| self.held[i].at <= tick)
            .min_by_key(|&i| {
                let h = &self.held[i];
                (h.at, h.sent, h.from, h.order)
            })?;
        let h = self.held.swap_remove(i);
        Some((h.from, h.msg))
    }

    /// Messages held (on their way to this agent).
    pub fn in_flight(&self) -> usize {
        self.held.len()
    }
}

/// The kind of a hunter's request in the report.
pub fn request_kind(r: &HunterRequest) -> Kind {
    match r {
        HunterRequest::Offer { .. } => Kind::Offer,
        HunterRequest::BidRequest { .. } => Kind::BidRequest,
        HunterRequest::Award { .. } => Kind::Award,
        HunterRequest::Regret { .. } => Kind::Regret,
    }
}

/// The kind of a gatherer's response in the report (none: an ack, which is not a negotiation
/// message of SPEC section 12).
pub fn response_kind(r: &GathererResponse) -> Option<Kind> {
    match r {
        GathererResponse::Accept | GathererResponse::Reject => Some(Kind::Reply),
        GathererResponse::Bid(_) | GathererResponse::Cost(_) => Some(Kind::Bid),
        GathererResponse::Ack => None,
    }
}
