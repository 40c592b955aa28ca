//! Typed errors of the state machines: a message that does not fit the receiver's state. They are
//! returned, counted and logged by the caller, never panicked on; the message itself is not applied.

use crate::ground::grid::Tile;
use crate::ground::ids::{AgentId, TaskId};
use crate::ground::messages::{GathererResponse, HunterRequest};
use thiserror::Error;

/// Why the world refused a gatherer-side allocator's claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ClaimRefusal {
    /// The task is not on this tick's board as that hunter's (never announced, dropped, or
    /// another hunter's).
    NotAnnounced,
    /// The gatherer's plan is full (`gatherer.queue` tasks assigned to it).
    NoRoom,
    /// Another gatherer's claim of the task was booked first.
    Taken,
    /// The share is not a finite number in [0, 1].
    BadShare,
}

/// A message an agent or the world did not expect in its current state.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ProtocolError {
    #[error("offered task {task} while already holding one")]
    OfferWhileHolding { task: TaskId },
    #[error("readiness for task {task}, which this hunter does not hold")]
    NotHolding { task: TaskId },
    #[error("second message of a kind that is sent once per tick, from {from}")]
    Duplicate { from: AgentId },
    #[error("a response from {from} with no request outstanding")]
    Unexpected { from: AgentId },
    #[error("response {got:?} from {from} does not answer the request")]
    WrongResponse {
        from: AgentId,
        got: GathererResponse,
    },
    #[error("request {got:?} from hunter {from} does not fit this gatherer's state")]
    WrongRequest { from: u32, got: HunterRequest },
    #[error("{what} names task {task}, which is not in the state it claims")]
    StaleTask { what: &'static str, task: TaskId },
    #[error("{what} names agent {agent}, which is not in this mission")]
    UnknownAgent { what: &'static str, agent: AgentId },
    #[error("{agent} rejoined, but it was not lost")]
    NotLost { agent: AgentId },
    #[error(
        "the agreement for task {task} does not match its negotiation (task, hunter or participants)"
    )]
    BadAgreement { task: TaskId },
    #[error("{what}: share or bid {value} is not a finite number in [0, 1]")]
    BadShare { what: &'static str, value: f64 },
    #[error("claim of task {task} by gatherer {gatherer} refused: {why:?}")]
    ClaimRefused {
        gatherer: u32,
        task: TaskId,
        why: ClaimRefusal,
    },
    /// A step that is not one legal move, goes beyond the agent's speed, or is taken by a
    /// hunter that holds a task.
    #[error("{agent} may not step from tile {from} to tile {to}")]
    IllegalStep {
        agent: AgentId,
        from: Tile,
        to: Tile,
    },
}
