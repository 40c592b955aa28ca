//! What agents and the world say to each other, phase by phase (SPEC section 7). These are the
//! model's own types; `hgmp-proto` maps them to fixed-size wire types. Nothing here knows how a
//! message travels.

pub use crate::ground::ids::{AgentId, Role, TaskId};

use crate::ground::comms::Tally;
use crate::ground::grid::Tile;
use serde::Serialize;

/// Phase 1, world -> one agent: where it stands and what happened to it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Observation {
    pub tick: u32,
    pub tile: Tile,
    /// Total distance the agent has moved, by the world's books.
    pub odometer: f64,
    /// Distance moved since this agent last gathered a task (or since the start).
    pub since_gather: f64,
    /// A hidden task the exclusive sensor gives this agent (hunters and generalists that are free).
    pub offered: Option<Sighting>,
    /// Tasks this agent gathered in the previous tick's move phase.
    pub gathered: Vec<TaskId>,
    /// A gatherer that rejoined within the recovery window: the tasks still assigned to it,
    /// to take back into its plan (empty otherwise).
    pub recovered: Vec<AssignedTask>,
    /// The world as notary (SPEC section 12, imperfect networks only): the agreements this agent
    /// reported that the world booked or voided in the last tick.
    pub settled: Vec<Settlement>,
    /// The central planner (`allocator = "central"`): tasks the world assigned to this
    /// gatherer in this tick, to take into its plan (empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub assigned: Vec<AssignedTask>,
}

impl Observation {
    /// An observation of `tile` in `tick` with nothing offered, gathered, recovered or
    /// settled, and no distance moved since the last gather (for tests and tools).
    pub fn plain(tick: u32, tile: Tile, odometer: f64) -> Self {
        Observation {
            tick,
            tile,
            odometer,
            since_gather: 0.0,
            offered: None,
            gathered: Vec::new(),
            recovered: Vec::new(),
            settled: Vec::new(),
            assigned: Vec::new(),
        }
    }
}

/// What the world made of an agreement an agent reported (SPEC section 12).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Settlement {
    pub task: TaskId,
    /// True: both parties reported it and the task is assigned. False: voided, the task stays
    /// with the hunter (and leaves the gatherer's plan).
    pub agreed: bool,
}

/// Phase 5, gatherer -> world (imperfect networks only): the agreement it made this tick, for
/// the world as notary.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Claim {
    pub hunter: u32,
    pub task: TaskId,
    pub share_gatherer: f64,
}

/// A task assigned to a gatherer, as the world's books hold it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AssignedTask {
    pub task: TaskId,
    pub tile: Tile,
    /// The gatherer's share P^g of the agreement.
    pub share: f64,
    /// The gatherer's odometer when it was agreed.
    pub agreed_odometer: f64,
}

/// A task and where it lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Sighting {
    pub task: TaskId,
    pub tile: Tile,
}

/// Phase 2, agent -> hunters (and the world): where it sensed this tick, and (hunters) the
/// frontier it is heading for. Receivers mark the sender's sensing disc as seen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MapShare {
    pub from: AgentId,
    pub tile: Tile,
    pub target: Option<Tile>,
}

/// Phase 2, hunter -> board: a held task looking for a gatherer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Announcement {
    pub hunter: u32,
    pub task: TaskId,
    pub tile: Tile,
    /// The hunter's cost c^h for the task.
    pub cost: f64,
    /// Tick of the task's first announcement.
    pub first_posted: u32,
}

/// Why a hunter gave a task up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DropReason {
    /// The hunter's profit interval is empty (state 3).
    Unprofitable,
    /// `hunter.patience` ticks passed without an agreement.
    Patience,
}

/// Phase 2, hunter -> world: the task goes back to `hidden`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Drop {
    pub hunter: u32,
    pub task: TaskId,
    pub reason: DropReason,
}

/// Phase 3, gatherer -> hunter: "I want to negotiate for your task".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Readiness {
    pub gatherer: u32,
    pub hunter: u32,
    pub task: TaskId,
}

/// Phase 4, hunter -> gatherer requests.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum HunterRequest {
    /// A bargaining offer of the gatherer's share; `index` counts offers from 0.
    Offer {
        task: TaskId,
        share_gatherer: f64,
        index: u8,
    },
    /// More than one gatherer is ready: please bid.
    BidRequest { task: TaskId },
    /// You won the auction and get this share.
    Award { task: TaskId, share_gatherer: f64 },
    /// The auction ended without you (lost, or the reserve was not met).
    Regret { task: TaskId },
}

/// Phase 4, gatherer -> hunter responses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum GathererResponse {
    Accept,
    Reject,
    Bid(f64),
    Ack,
    /// A sequential single-item auction's bid (`allocator = "ssi"`): the marginal path cost of
    /// inserting the task into the bidder's plan, in tiles (finite, >= 0; the lowest wins).
    Cost(f64),
}

/// How a negotiation was run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NegotiationKind {
    Bargain,
    Auction,
    /// A gatherer-side allocator's claim, booked by the world (no negotiation).
    Claim,
}

/// An agreement: the task goes to the gatherer with these shares of I_ex.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Agreement {
    pub hunter: u32,
    pub gatherer: u32,
    pub task: TaskId,
    pub share_hunter: f64,
    pub share_gatherer: f64,
    pub kind: NegotiationKind,
}

/// Phase 4, hunter -> world: how its negotiation of this tick ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NegotiationReport {
    pub hunter: u32,
    pub task: TaskId,
    pub kind: NegotiationKind,
    pub participants: Vec<u32>,
    pub offers_sent: u8,
    pub offers_rejected: u8,
    pub agreement: Option<Agreement>,
}

/// Phase 5, agent -> world: the tiles it steps through this tick (at most its speed; empty to
/// stay), the agreement a gatherer made (imperfect networks) or its claim, and the agent's
/// message counts of this tick.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Step {
    pub tiles: Vec<Tile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub claim: Option<Claim>,
    /// None when it counted nothing this tick.
    #[serde(skip)]
    pub tally: Option<Box<Tally>>,
}

impl Step {
    /// A step through `tiles` and nothing else.
    pub fn through(tiles: Vec<Tile>) -> Step {
        Step {
            tiles,
            ..Step::default()
        }
    }
}

/// A gatherer-to-gatherer message of a gatherer-side allocator (CBBA's consensus, a user's own):
/// entries whose meaning the allocator gives them. It travels under SPEC section 12 like every
/// negotiation message: sent in phase 3 of tick t, it is read in phase 3 of tick
/// t + 1 + `comms.latency_to_gatherer`, unless it was lost or out of range.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PeerMessage {
    /// The gatherer that sent it.
    pub from: u32,
    /// The gatherer it is for (`None`: every other gatherer, one message each).
    pub to: Option<u32>,
    /// At most [`crate::ground::limits::MAX_PEER_ENTRIES`].
    pub entries: Vec<PeerEntry>,
}

/// One entry of a [`PeerMessage`]: three numbers and a value, plain data that crosses
/// processes (and languages) as it is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PeerEntry {
    pub task: TaskId,
    pub agent: u32,
    pub tick: u32,
    pub value: f64,
}
