//! The recording's types, as they are written (postcard, field order is the format): the header
//! and one frame per tick. The header's parameters are written key by key in the order of
//! `hgmp_config::recorded_keys` (`params.rs`). docs/recording.md describes the bytes for other
//! tools; change a type here only together with [`FORMAT_VERSION`] and that page.

use hgmp_model::params::Params;
use serde::{Deserialize, Serialize};

/// The first 8 bytes of every recording.
pub const MAGIC: [u8; 8] = *b"HGMPREC\n";

/// The layout of the records after the magic; bumped whenever a type of this module changes,
/// or a key is added to the recorded parameters, or what the end record's report holds. 3: the
/// `allocator` key; 4: `Frame::events` and the exploration keys of reference mode
/// (`hunter.frontier_search` and the four after it); 5: the report's `mission.comms` on a
/// perfect network too ([`COMMS_ON_EVERY_NETWORK`]).
pub const FORMAT_VERSION: u32 = 6;

/// The first format whose end report counts a perfect network's messages (`mission.comms`);
/// the report of an older recording has that section on an imperfect network only.
pub const COMMS_ON_EVERY_NETWORK: u32 = 5;

/// The oldest format this hgmp reads (a key added since takes its default).
pub const OLDEST_FORMAT: u32 = hgmp_config::FIRST_FORMAT;

/// The first record: everything needed to run the mission again. The reader decodes it by the
/// file's format version (`reader.rs`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Header {
    /// Equal to [`FORMAT_VERSION`] of the writer (also written in clear after the magic).
    pub format_version: u32,
    /// `hgmp_model::wire::PROTOCOL_VERSION` of the runtime that ran the mission.
    pub protocol_version: u16,
    /// The hgmp release that wrote the recording.
    pub hgmp_version: String,
    /// The mission seed (also in `params`).
    pub seed: u64,
    /// Which runtime ran it: `inproc` or `ipc` (informative only: both give the same mission).
    pub transport: String,
    /// The full validated configuration, written key by key (`params.rs`).
    #[serde(serialize_with = "crate::params::encode")]
    pub params: Params,
    /// The agents in sender order; frames list agents in this order.
    pub agents: Vec<AgentRef>,
}

/// A record after the header.
// One record at a time is decoded and dropped (frames are the records): no box needed.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Record {
    /// The world after one tick.
    Frame(Frame),
    /// The mission ended normally: its final report.
    End(End),
}

/// The last record of a mission that ran to its end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct End {
    pub ticks: u32,
    /// The report exactly as `hgmp run --json` writes it.
    pub report_json: String,
}

/// An agent: role and index within the role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AgentRef {
    pub role: RoleRec,
    pub index: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RoleRec {
    Hunter,
    Gatherer,
    Generalist,
}

/// The world at the end of one tick (after the move phase and the respawns).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// The tick that just ended (0 for the first).
    pub tick: u32,
    /// `World::digest()` after the tick: a replay must compute the same.
    pub digest: u64,
    /// Every agent, in the header's order.
    pub agents: Vec<AgentFrame>,
    /// Every task not yet gathered, by id.
    pub tasks: Vec<TaskFrame>,
    /// The board of this tick's announce phase, in hunter order.
    pub board: Vec<BoardEntry>,
    /// Agreements booked in this tick.
    pub agreements: Vec<AgreementRec>,
    /// Tasks dropped by their hunters in this tick.
    pub drops: Vec<DropRec>,
    /// Tasks gathered in this tick: (agent slot, task).
    pub gathered: Vec<(u32, u32)>,
    /// Tasks spawned at the end of this tick: (task, tile).
    pub spawned: Vec<(u32, u32)>,
    /// Faults: agent slots the runtime reported lost in this tick.
    pub lost: Vec<u32>,
    /// What the fault plan and the runtime did to agents in this tick, in order (format 4).
    pub events: Vec<EventRec>,
    /// Tasks gathered so far (gamma_t).
    pub gathered_total: u32,
    /// Agreements so far.
    pub agreements_total: u32,
    /// eta_t after this tick.
    pub eta_t: f64,
}

/// A frame of formats 2 and 3: no `events`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameV2 {
    pub tick: u32,
    pub digest: u64,
    pub agents: Vec<AgentFrame>,
    pub tasks: Vec<TaskFrame>,
    pub board: Vec<BoardEntry>,
    pub agreements: Vec<AgreementRec>,
    pub drops: Vec<DropRec>,
    pub gathered: Vec<(u32, u32)>,
    pub spawned: Vec<(u32, u32)>,
    pub lost: Vec<u32>,
    pub gathered_total: u32,
    pub agreements_total: u32,
    pub eta_t: f64,
}

impl From<FrameV2> for Frame {
    fn from(f: FrameV2) -> Frame {
        Frame {
            tick: f.tick,
            digest: f.digest,
            agents: f.agents,
            tasks: f.tasks,
            board: f.board,
            agreements: f.agreements,
            drops: f.drops,
            gathered: f.gathered,
            spawned: f.spawned,
            lost: f.lost,
            events: Vec::new(),
            gathered_total: f.gathered_total,
            agreements_total: f.agreements_total,
            eta_t: f.eta_t,
        }
    }
}

/// A record of formats 2 and 3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum RecordV2 {
    Frame(FrameV2),
    End(End),
}

/// What happened to an agent in a tick (`hgmp_model::world::TickEvent`): what a re-simulation
/// plays again. Phases are numbered as in SPEC section 7 (1 observe ... 5 move; a loss "before
/// phase 1" took no part in the tick, "before 6" after all its messages).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EventRec {
    /// A fault of the schedule, a restart by rule, or the end of an absence (the tick's start).
    Played {
        slot: u32,
        cause: CauseRec,
        outcome: OutcomeRec,
    },
    /// Lost without the plan, before phase `phase`; `noticed`: 0 plan, 1 dead node, 2 exited,
    /// 3 deadline, 4 runtime.
    Lost { slot: u32, phase: u8, noticed: u8 },
    /// Back with a fresh state at the tick's start without the plan: by its restart rule after
    /// an unplanned loss, or by itself.
    Rejoined { slot: u32, restarted: bool },
    /// Its message of phase `phase` did not come in time.
    Missed { slot: u32, phase: u8 },
    /// Format 6: gatherer `slot`, lost during this tick's negotiation (a `Lost` of it follows),
    /// answered the first `requests` of the requests of the hunter in slot `hunter`, none after.
    Answered {
        slot: u32,
        hunter: u32,
        requests: u32,
    },
}

/// What caused a played change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CauseRec {
    /// `kind`: 0 kill, 1 stop, 2 continue, 3 crash, 4 silence, 5 rejoin; `phase` as above.
    Fault {
        kind: u8,
        duration: Option<u32>,
        phase: u8,
    },
    Restart,
    AbsenceOver,
}

/// What a played fault did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum OutcomeRec {
    /// Lost before phase `0`.
    Lost(u8),
    Absent,
    Back,
    Rejoined,
    /// Nothing: 0 lost, 1 absent already, 2 not stopped, 3 not lost, 4 late.
    Skipped(u8),
}

/// One agent after a tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentFrame {
    pub tile: u32,
    pub alive: bool,
    /// Hunters: the task held; generalists: the task claimed.
    pub holding: Option<u32>,
    /// Agreements (hunters) or tasks gathered (gatherers, generalists) so far.
    pub tasks: u32,
    /// Booked cost so far (generalists: their distance).
    pub cost: f64,
    /// Distance moved so far.
    pub distance: f64,
}

/// A task that exists (not gathered).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskFrame {
    pub id: u32,
    pub tile: u32,
    pub state: TaskStateRec,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TaskStateRec {
    Hidden,
    /// Held by this hunter (index among hunters).
    Held(u32),
    /// Assigned to (or claimed by) this agent slot.
    Assigned(u32),
}

/// A board announcement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoardEntry {
    pub hunter: u32,
    pub task: u32,
    pub tile: u32,
    pub cost: f64,
    pub first_posted: u32,
}

/// An agreement: the task goes to the gatherer with these shares of I_ex.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgreementRec {
    pub hunter: u32,
    pub gatherer: u32,
    pub task: u32,
    pub share_hunter: f64,
    pub share_gatherer: f64,
    pub kind: KindRec,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum KindRec {
    Bargain,
    Auction,
    /// A gatherer-side allocator's claim (`allocator` greedy, cbba or a user's).
    Claim,
}

/// A hunter gave its task up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DropRec {
    pub hunter: u32,
    pub task: u32,
    /// 0: unprofitable (state 3), 1: patience ran out.
    pub reason: u8,
}

/// Blocked tiles before the world is built: the recorded value of `grid.obstacles` (and
/// `grid.map`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ObstaclesRec {
    None,
    Random {
        density: f64,
    },
    /// A map file's blocked tiles, row-major, one bit per tile (bit i % 8 of byte i / 8).
    Map {
        name: String,
        blocked: Vec<u8>,
    },
}
