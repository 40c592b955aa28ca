//! The negotiation's network (SPEC section 12): latency, loss and range of the messages between
//! hunters and gatherers, decided deterministically. Every message's fate is a pure function of
//! (mission seed, tick, sender, receiver, the sender's message number in that tick) and the two
//! agents' tiles, so the sender computes it the same way in every process and transport.
//!
//! With [`Comms::perfect`] (the defaults) nothing here changes a mission: every message is
//! delivered in the tick it is sent, as sections 5-7 assume. What became of the messages is
//! counted here too ([`Tally`], which agents send with their step, and the report's
//! [`CommsReport`]).

use crate::ground::grid::Tile;
use crate::ground::ids::{AgentId, Role};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which announcements a gatherer considers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoardScope {
    /// Every announcement on the board (the paper).
    Global,
    /// Only those of hunters within `comms.range` of the gatherer.
    InRange,
}

/// The `[comms]` section: how negotiation messages travel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Comms {
    /// Ticks a message towards a hunter takes (readiness, replies, bids).
    pub latency_to_hunter: u32,
    /// Ticks a message towards a gatherer takes (offers, bid requests, awards, regrets).
    pub latency_to_gatherer: u32,
    /// Probability in [0, 1) that a message is lost.
    pub loss: f64,
    /// Euclidean distance in tiles beyond which a message is not delivered (none: unlimited).
    pub range: Option<f64>,
    pub board: BoardScope,
    /// Ticks a party waits for the reply it needs before it gives up.
    pub timeout: u32,
}

impl Default for Comms {
    fn default() -> Self {
        Comms::perfect()
    }
}

impl Comms {
    /// The paper's network: everything arrives at once.
    pub const fn perfect() -> Self {
        Comms {
            latency_to_hunter: 0,
            latency_to_gatherer: 0,
            loss: 0.0,
            range: None,
            board: BoardScope::Global,
            timeout: 1,
        }
    }

    /// True when no knob makes the network imperfect: the mission is that of sections 5-7
    /// exactly (the timeout then never matters, nor the board's scope: with an unlimited
    /// range every hunter is in range).
    pub fn is_perfect(&self) -> bool {
        self.latency_to_hunter == 0
            && self.latency_to_gatherer == 0
            && self.loss == 0.0
            && self.range.is_none()
    }

    /// The default timeout for these latencies: a reply can take both of them.
    pub fn default_timeout(latency_to_hunter: u32, latency_to_gatherer: u32) -> u32 {
        latency_to_hunter
            .saturating_add(latency_to_gatherer)
            .saturating_add(1)
    }

    /// Ticks a message towards an agent of `role` takes.
    pub fn latency_to(&self, role: Role) -> u32 {
        match role {
            Role::Hunter => self.latency_to_hunter,
            _ => self.latency_to_gatherer,
        }
    }

    /// Whether `a` and `b` (tiles of a grid `width` wide) are within range.
    pub fn in_range(&self, width: u32, a: Tile, b: Tile) -> bool {
        match self.range {
            None => true,
            Some(r) => distance(width, a, b) <= r,
        }
    }

    /// What becomes of the `seq`-th message `from` sends in `tick` to `to`, the two standing on
    /// `from_tile` and `to_tile` (`None`: unknown, then range does not apply).
    pub fn fate(&self, seed: u64, tick: u32, send: Send, width: u32) -> Fate {
        if let (Some(a), Some(b)) = (send.from_tile, send.to_tile)
            && !self.in_range(width, a, b)
        {
            return Fate::OutOfRange;
        }
        if self.loss > 0.0 && uniform(seed, tick, send.from, send.to, send.seq) < self.loss {
            return Fate::Lost;
        }
        Fate::Deliver {
            at: tick.saturating_add(self.latency_to(send.to.role)),
        }
    }
}

/// One message about to be sent, for [`Comms::fate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Send {
    pub from: AgentId,
    pub to: AgentId,
    /// The sender's message number in this tick, from 0.
    pub seq: u32,
    pub from_tile: Option<Tile>,
    pub to_tile: Option<Tile>,
}

/// What becomes of a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Fate {
    /// Delivered in phase 4 of tick `at`.
    Deliver {
        at: u32,
    },
    Lost,
    OutOfRange,
}

fn distance(width: u32, a: Tile, b: Tile) -> f64 {
    let w = width.max(1);
    let (ax, ay) = ((a % w) as f64, (a / w) as f64);
    let (bx, by) = ((b % w) as f64, (b / w) as f64);
    ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt()
}

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn agent_key(a: AgentId) -> u64 {
    let role = match a.role {
        Role::Hunter => 1u64,
        Role::Gatherer => 2,
        Role::Generalist => 3,
    };
    (role << 32) | a.index as u64
}

/// A uniform draw in [0, 1) from the counter (seed, tick, from, to, seq): a chain of SplitMix64
/// mixes, so the same key gives the same draw in every process, whatever ran before it.
pub fn uniform(seed: u64, tick: u32, from: AgentId, to: AgentId, seq: u32) -> f64 {
    let mut h = mix(seed ^ 0x4847_4d50_636f_6d6d); // "HGMPcomm"
    for word in [tick as u64, agent_key(from), agent_key(to), seq as u64] {
        h = mix(h ^ word);
    }
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The kinds of negotiation message, in report order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    Readiness,
    Offer,
    Reply,
    BidRequest,
    Bid,
    Award,
    Regret,
    /// A gatherer-to-gatherer message of a gatherer-side allocator (CBBA's consensus).
    Peer,
}

impl Kind {
    pub const ALL: [Kind; 8] = [
        Kind::Readiness,
        Kind::Offer,
        Kind::Reply,
        Kind::BidRequest,
        Kind::Bid,
        Kind::Award,
        Kind::Regret,
        Kind::Peer,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Readiness => "readiness",
            Kind::Offer => "offer",
            Kind::Reply => "reply",
            Kind::BidRequest => "bid_request",
            Kind::Bid => "bid",
            Kind::Award => "award",
            Kind::Regret => "regret",
            Kind::Peer => "peer",
        }
    }
}

/// What became of the messages of one kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct KindTally {
    pub sent: u32,
    /// Reached the receiver while it still waited for it.
    pub delivered: u32,
    /// Reached the receiver after it had given up (timed out) or moved on.
    pub late: u32,
    pub lost: u32,
    pub out_of_range: u32,
}

impl KindTally {
    /// Saturating: counts come from other processes, which may say anything.
    fn add(&mut self, o: &KindTally) {
        self.sent = self.sent.saturating_add(o.sent);
        self.delivered = self.delivered.saturating_add(o.delivered);
        self.late = self.late.saturating_add(o.late);
        self.lost = self.lost.saturating_add(o.lost);
        self.out_of_range = self.out_of_range.saturating_add(o.out_of_range);
    }

    /// Those that reached their end: delivered, late, lost or out of range.
    fn settled(&self) -> u32 {
        self.delivered
            .saturating_add(self.late)
            .saturating_add(self.lost)
            .saturating_add(self.out_of_range)
    }
}

/// An agent's (or the mission's) counts of negotiation messages, by kind, and of
/// conversations that ended because a reply never came.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    pub kinds: [KindTally; 8],
    pub timeouts: u32,
}

impl Tally {
    pub fn kind(&mut self, k: Kind) -> &mut KindTally {
        &mut self.kinds[k as usize]
    }

    /// Count a message sent, with its fate.
    pub fn sent(&mut self, k: Kind, fate: Fate) {
        let t = self.kind(k);
        t.sent += 1;
        match fate {
            Fate::Deliver { .. } => {}
            Fate::Lost => t.lost += 1,
            Fate::OutOfRange => t.out_of_range += 1,
        }
    }

    pub fn add(&mut self, o: &Tally) {
        for (a, b) in self.kinds.iter_mut().zip(&o.kinds) {
            a.add(b);
        }
        self.timeouts = self.timeouts.saturating_add(o.timeouts);
    }

    /// The counts as 41 numbers (kind by kind: sent, delivered, late, lost, out of range; then
    /// the timeouts), for the wire.
    pub fn to_words(&self) -> [u32; TALLY_WORDS] {
        let mut w = [0; TALLY_WORDS];
        for (i, k) in self.kinds.iter().enumerate() {
            w[i * 5..i * 5 + 5].copy_from_slice(&[
                k.sent,
                k.delivered,
                k.late,
                k.lost,
                k.out_of_range,
            ]);
        }
        w[TALLY_WORDS - 1] = self.timeouts;
        w
    }

    pub fn from_words(w: &[u32; TALLY_WORDS]) -> Tally {
        let mut t = Tally::default();
        for (i, k) in t.kinds.iter_mut().enumerate() {
            let s = &w[i * 5..i * 5 + 5];
            *k = KindTally {
                sent: s[0],
                delivered: s[1],
                late: s[2],
                lost: s[3],
                out_of_range: s[4],
            };
        }
        t.timeouts = w[TALLY_WORDS - 1];
        t
    }
}

impl Tally {
    /// The report's `comms` section for these counts and the agreements the world voided.
    pub fn report(&self, voided: u32) -> CommsReport {
        let counts = |k: &KindTally| MessageCounts {
            sent: k.sent,
            delivered: k.delivered,
            late: k.late,
            lost: k.lost,
            out_of_range: k.out_of_range,
            in_flight: k.sent.saturating_sub(k.settled()),
        };
        let mut all = KindTally::default();
        let mut by_kind = BTreeMap::new();
        for k in Kind::ALL {
            let t = &self.kinds[k as usize];
            all.add(t);
            // Only gatherer-side allocators send peer messages: the other reports keep their
            // bytes.
            if k != Kind::Peer || t.sent > 0 {
                by_kind.insert(k.name().to_owned(), counts(t));
            }
        }
        CommsReport {
            total: counts(&all),
            by_kind,
            timeouts: self.timeouts,
            voided,
        }
    }
}

/// What became of the negotiation's messages, of one kind or of all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MessageCounts {
    pub sent: u32,
    /// Reached the receiver while it still waited for it.
    pub delivered: u32,
    /// Reached the receiver after it had given up on it (timed out) or moved on.
    pub late: u32,
    pub lost: u32,
    pub out_of_range: u32,
    /// Still on their way when the mission ended: sent - delivered - late - lost - out_of_range.
    pub in_flight: u32,
}

/// The report's `comms` section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CommsReport {
    pub total: MessageCounts,
    /// By kind: readiness, offer, reply, bid_request, bid, award, regret.
    pub by_kind: BTreeMap<String, MessageCounts>,
    /// Conversations that ended because a reply never came (hunters and gatherers).
    pub timeouts: u32,
    /// Agreements the world voided as notary: one party reported it, the other did not within
    /// the timeout.
    pub voided: u32,
}

/// Numbers in [`Tally::to_words`].
pub const TALLY_WORDS: usize = 8 * 5 + 1;

#[cfg(test)]
mod tests {
    use super::*;

    fn send(seq: u32) -> Send {
        Send {
            from: AgentId::hunter(0),
            to: AgentId::gatherer(1),
            seq,
            from_tile: Some(0),
            to_tile: Some(0),
        }
    }

    #[test]
    fn perfect_network_delivers_at_once() {
        let c = Comms::perfect();
        assert!(c.is_perfect());
        for seq in 0..100 {
            assert_eq!(c.fate(7, 3, send(seq), 10), Fate::Deliver { at: 3 });
        }
    }

    #[test]
    fn latency_depends_on_the_receiver() {
        let c = Comms {
            latency_to_hunter: 1,
            latency_to_gatherer: 3,
            ..Comms::perfect()
        };
        assert!(!c.is_perfect());
        assert_eq!(c.fate(7, 10, send(0), 10), Fate::Deliver { at: 13 });
        let back = Send {
            from: AgentId::gatherer(1),
            to: AgentId::hunter(0),
            ..send(0)
        };
        assert_eq!(c.fate(7, 10, back, 10), Fate::Deliver { at: 11 });
    }

    #[test]
    fn range_is_euclidean_between_the_tiles() {
        let c = Comms {
            range: Some(5.0),
            ..Comms::perfect()
        };
        // (0,0) to (3,4) is 5: in range; (0,0) to (4,4) is not.
        let at = |to| Send {
            to_tile: Some(to),
            ..send(0)
        };
        assert_eq!(c.fate(1, 0, at(43), 10), Fate::Deliver { at: 0 });
        assert_eq!(c.fate(1, 0, at(44), 10), Fate::OutOfRange);
        // An unknown tile: range does not apply.
        let unknown = Send {
            to_tile: None,
            ..send(0)
        };
        assert_eq!(c.fate(1, 0, unknown, 10), Fate::Deliver { at: 0 });
    }

    #[test]
    fn loss_is_a_counter_based_draw_near_its_rate() {
        let c = Comms {
            loss: 0.2,
            ..Comms::perfect()
        };
        let n = 20_000;
        let lost = (0..n)
            .filter(|&i| c.fate(3, i / 7, send(i % 7), 10) == Fate::Lost)
            .count();
        let rate = lost as f64 / n as f64;
        assert!((rate - 0.2).abs() < 0.015, "rate {rate}");
        // The same key, the same fate; another key, another draw.
        assert_eq!(
            uniform(3, 5, AgentId::hunter(0), AgentId::gatherer(1), 2),
            uniform(3, 5, AgentId::hunter(0), AgentId::gatherer(1), 2)
        );
        assert_ne!(
            uniform(3, 5, AgentId::hunter(0), AgentId::gatherer(1), 2),
            uniform(3, 5, AgentId::hunter(0), AgentId::gatherer(1), 3)
        );
    }

    #[test]
    fn golden_draws() {
        // Pins the draw: a change here changes every mission with loss.
        let d: Vec<u32> = (0..4)
            .map(|s| (uniform(7, 1, AgentId::gatherer(0), AgentId::hunter(2), s) * 1e6) as u32)
            .collect();
        assert_eq!(d, GOLDEN, "comms draw drifted: {d:?}");
    }

    const GOLDEN: [u32; 4] = [973951, 700882, 250479, 926653];

    #[test]
    fn counts_from_other_processes_saturate() {
        let huge = Tally::from_words(&[u32::MAX; TALLY_WORDS]);
        let mut t = huge;
        t.add(&huge);
        assert_eq!(t, huge);
        assert_eq!(t.report(0).total.in_flight, 0);
    }

    #[test]
    fn tally_words_round_trip() {
        let mut t = Tally::default();
        t.sent(Kind::Offer, Fate::Lost);
        t.sent(Kind::Bid, Fate::OutOfRange);
        t.kind(Kind::Regret).delivered = 4;
        t.timeouts = 2;
        assert_eq!(Tally::from_words(&t.to_words()), t);
    }
}
