//! World -> agents: the phase signal, the observations of phase 1, the board and map shares of
//! phase 3. All fan out: one publisher (the world), every agent subscribes.

use crate::header::Header;
use iceoryx2::prelude::*;

/// Header kinds of this module.
pub mod kind {
    pub const PHASE: u16 = 1;
    pub const OBSERVATION: u16 = 2;
    pub const BOARD: u16 = 3;
    /// An extra entry of the observation slice: a task handed back to a gatherer that
    /// rejoined within the recovery window.
    pub const RECOVERED: u16 = 4;
    /// An extra entry of the observation slice: the world's word on an agreement the agent
    /// reported (imperfect networks, SPEC section 12).
    pub const SETTLED: u16 = 5;
    /// An extra entry of the observation slice: a task the central planner assigned to a
    /// gatherer in this tick (`allocator = "central"`), laid out as `RECOVERED`.
    pub const ASSIGNED: u16 = 6;
}

/// Values of [`ObservationWire::status`].
pub mod status {
    /// The world counts this agent in: it answers the phases.
    pub const MEMBER: u32 = 0;
    /// The world gave up on this agent (dead or silent): a process that still reads this has
    /// lost its place and must join again, with a fresh state.
    pub const LOST: u32 = 1;
    /// Absent by a planned fault (stopped or silent): the world does not wait for it, and
    /// nobody asks it anything, until it is back.
    pub const ABSENT: u32 = 2;
}

/// Phase numbers of [`Phase::phase`]: the five of SPEC section 7, then the end of the mission.
pub mod phase {
    pub const OBSERVE: u32 = 1;
    pub const ANNOUNCE: u32 = 2;
    pub const READY: u32 = 3;
    pub const NEGOTIATE: u32 = 4;
    pub const MOVE: u32 = 5;
    /// The mission is over: agents exit.
    pub const FINISH: u32 = 6;
    /// The world gives up (an error): agents exit with a message.
    pub const ABORT: u32 = 7;
    /// Every agent has joined: the first tick follows.
    pub const START: u32 = 8;

    /// `Phase::items` of NEGOTIATE and MOVE: only the agents a negotiation involves act
    /// (fused phases, perfect network). In phase 4 a hunter that holds a readiness message of
    /// this tick; in phase 5 such a hunter and a gatherer that sent one. The world knows them
    /// from the replies to READY (`ToWorld::ready_for`) and wakes only them; the others keep
    /// the step they sent with that reply and send nothing.
    pub const INVOLVED: u32 = 0;
    /// `Phase::items` of NEGOTIATE and MOVE: every agent acts (hunters in phase 4).
    pub const EVERYONE: u32 = 1;

    pub fn name(p: u32) -> &'static str {
        match p {
            OBSERVE => "observe",
            ANNOUNCE => "announce",
            READY => "ready",
            NEGOTIATE => "negotiate",
            MOVE => "move",
            FINISH => "finish",
            ABORT => "abort",
            START => "start",
            _ => "unknown",
        }
    }
}

/// "Phase `phase` of tick `header.tick` begins."
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Phase")]
pub struct Phase {
    pub header: Header,
    pub phase: u32,
    /// Number of items in the data sample of this phase (observations, board items), so that
    /// an agent knows the one it reads is complete; NEGOTIATE and MOVE: who acts
    /// (`phase::INVOLVED` or `phase::EVERYONE`).
    pub items: u32,
}

/// One agent's observation (SPEC phase 1); the world sends all of them in one slice sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::Observation")]
pub struct ObservationWire {
    pub header: Header,
    /// The slot of the agent this observation is for.
    pub agent: u32,
    pub tile: u32,
    pub odometer: f64,
    pub since_gather: f64,
    /// `NONE` when nothing is offered.
    pub offered_task: u32,
    pub offered_tile: u32,
    pub gathered_len: u32,
    pub gathered: [u32; crate::MAX_GATHERED],
    /// [`status`]: member or lost.
    pub status: u32,
    pub _reserved: u32,
    /// The iceoryx2 node id (`UniqueNodeId::value`, low word first) the agent of this slot
    /// joined from, 0 if none: how agents know who may speak for a slot on the ports they share
    /// (readiness, requests), since only the world can publish on `obs`.
    pub node: [u64; 2],
}

/// What a board item is.
pub mod item {
    /// A hunter's announcement.
    pub const ANNOUNCEMENT: u32 = 1;
    /// An agent's map share.
    pub const SHARE: u32 = 2;
    /// Phase 4 with `phase::INVOLVED`, in a board sample of its own published just before
    /// the phase: `agent` is the slot of a hunter the negotiation involves (`NONE`: nobody).
    /// A hunter not named reads no readiness that tick.
    pub const INVOLVED: u32 = 3;
}

/// One entry of phase 3's data: an announcement (as the world accepted it) or a map share. The
/// announcements come first, then the shares: an agent with no use for shares stops at the first.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::BoardItem")]
pub struct BoardItem {
    pub header: Header,
    pub item: u32,
    /// Announcement: the hunter's index. Share: the sender's slot.
    pub agent: u32,
    pub task: u32,
    pub tile: u32,
    /// Announcement: the tick of the first posting. Share: the target tile or `NONE`.
    pub extra: u32,
    pub _reserved: u32,
    /// Announcement: the hunter's cost c^h.
    pub cost: f64,
}
