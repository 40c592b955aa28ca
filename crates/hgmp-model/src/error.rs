//! Typed errors of the state machines: a message that does not fit the receiver's state. They are
//! returned, counted and logged by the caller, never panicked on; the state is left unchanged.

use crate::messages::{AgentId, GathererResponse, HunterRequest, TaskId};
use thiserror::Error;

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
    #[error("{what}: share or bid {value} is not a finite number in [0, 1]")]
    BadShare { what: &'static str, value: f64 },
}
