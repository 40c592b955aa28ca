//! The `Transport` trait: how the world's tick loop reaches the agents, one call per phase of
//! SPEC section 7. Each call returns when every agent is done with that phase (the barrier), with
//! what the agents sent the world, sorted by sender. Agent-to-agent traffic of the phase (the
//! readiness messages of phase 3, the offers, bids and awards of phase 4) stays inside the
//! transport. Implementations: [`crate::inproc::InProc`] and, in `hgmp-ipc`, the iceoryx2 one.

use hgmp_model::messages::{
    AgentId, Announcement, Drop, MapShare, NegotiationReport, Observation, Step,
};
use hgmp_model::metrics::Report;
use hgmp_model::world::TickEvent;
use thiserror::Error;

/// What the agents said in phase 2, each list in sender order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Announced {
    pub shares: Vec<MapShare>,
    pub announcements: Vec<Announcement>,
    pub drops: Vec<Drop>,
}

impl Announced {
    /// Add what one agent said (agents in sender order).
    pub fn push(
        &mut self,
        share: MapShare,
        announcement: Option<Announcement>,
        drop: Option<Drop>,
    ) {
        self.shares.push(share);
        self.announcements.extend(announcement);
        self.drops.extend(drop);
    }
}

/// A transport failed so that the mission cannot go on.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TransportError {
    #[error("{agent} missed the deadline of phase {phase} in tick {tick}")]
    Deadline {
        agent: AgentId,
        phase: &'static str,
        tick: u32,
    },
    #[error("{agent} is gone: {why}")]
    AgentLost { agent: AgentId, why: String },
    #[error("transport failure: {0}")]
    Other(String),
}

/// One call per phase; see the module doc.
pub trait Transport {
    /// Before phase 1: what happened to agents at the start of this tick, in order: the
    /// faults and restarts of the plan (`TickEvent::Played`), losses the runtime found before
    /// the tick (`Lost` before `Observe`), agents back by themselves (`Rejoined`). The world
    /// plays them before its observations. Without faults: none.
    fn begin_tick(&mut self, _tick: u32) -> Result<Vec<TickEvent>, TransportError> {
        Ok(Vec::new())
    }

    /// Phase 1: hand every agent its observation.
    fn observe(
        &mut self,
        tick: u32,
        observations: Vec<(AgentId, Observation)>,
    ) -> Result<(), TransportError>;

    /// Phase 2: every agent's map share, and the hunters' announcements and drops.
    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError>;

    /// Phase 3: every agent gets the board as the world accepted it and the others' map
    /// shares; gatherers choose a partner and send their readiness messages to hunters.
    fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Result<(), TransportError>;

    /// Phase 4: each hunter with readiness messages negotiates; the reports, in hunter order.
    fn negotiate(&mut self, tick: u32) -> Result<Vec<NegotiationReport>, TransportError>;

    /// Phase 5: every agent's step, in sender order.
    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError>;

    /// The mission is over; agents may stop.
    fn finish(&mut self, report: &Report) -> Result<(), TransportError>;

    /// After phase 5: what happened to agents during the tick, in order: losses the runtime
    /// found (`TickEvent::Lost`, with the phase from which the agent's messages were not used)
    /// and missed deadlines (`Missed`). The world returns a lost agent's tasks to `hidden`.
    /// A planned loss during the tick is not among them: the world has it from its plan.
    fn take_lost(&mut self) -> Vec<TickEvent> {
        Vec::new()
    }

    /// Messages the agents refused as not fitting their state (counted into the report).
    fn refused_messages(&self) -> u32 {
        0
    }
}
