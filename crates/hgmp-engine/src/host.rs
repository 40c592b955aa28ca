//! What an agent does in each phase, whatever carries its messages: the glue between the
//! model's state machines and a transport. The in-process transport calls these for every agent;
//! an agent process of the iceoryx2 runtime calls them for itself. No model rule lives here,
//! only the call order of SPEC section 7, which every transport follows by calling these:
//!
//! 1. [`Agent::observe`] (phase 1), 2. [`Agent::announce`] (phase 2), 3. [`Agent::ready`]
//!    (phase 3), 4. [`negotiate`] for each hunter with readiness messages, then
//!    [`Agent::end_negotiation`] for every agent (phase 4), 5. [`Agent::step`] (phase 5).
//!
//! [`Agent::step`] may be asked more than once in a tick and gives the same step each time
//! (it changes nothing an agent decides by): the iceoryx2 runtime's fused phases ask for it
//! with the reply to phase 3, and again in phase 5 when someone negotiated
//! (`tests/call_order.rs` checks it).

use hgmp_model::error::ProtocolError;
use hgmp_model::explore::Discs;
use hgmp_model::gatherer::Gatherer;
use hgmp_model::generalist::Generalist;
use hgmp_model::grid::Grid;
use hgmp_model::hunter::Hunter;
use hgmp_model::messages::{
    AgentId, Announcement, Drop, GathererResponse, HunterRequest, MapShare, NegotiationReport,
    Observation, Readiness, Role, Step,
};
use hgmp_model::params::Params;
use std::sync::Arc;

/// One agent's state machine, of any role. (Built once per mission and never moved in the tick
/// loop, so the size difference between variants costs nothing.)
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Agent {
    Hunter(Hunter),
    Gatherer(Gatherer),
    Generalist(Generalist),
}

/// What an agent says in phase 2.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseTwo {
    pub share: MapShare,
    pub announcement: Option<Announcement>,
    pub drop: Option<Drop>,
}

/// The gatherers a hunter talks to in phase 4. `None` means the gatherer did not answer.
pub trait Peers {
    fn request(
        &mut self,
        gatherer: u32,
        from_hunter: u32,
        req: HunterRequest,
    ) -> Option<GathererResponse>;
}

impl Agent {
    /// The agent with this id, as the mission's parameters make it.
    pub fn new(id: AgentId, params: &Params, grid: Arc<Grid>, discs: Arc<Discs>) -> Self {
        match id.role {
            Role::Hunter => Agent::Hunter(Hunter::new(id.index, params, grid, discs)),
            Role::Gatherer => Agent::Gatherer(Gatherer::new(id.index, params, grid)),
            Role::Generalist => Agent::Generalist(Generalist::new(id.index, params, grid, discs)),
        }
    }

    pub fn id(&self) -> AgentId {
        match self {
            Agent::Hunter(h) => AgentId::hunter(h.id()),
            Agent::Gatherer(g) => AgentId::gatherer(g.id()),
            Agent::Generalist(s) => AgentId::generalist(s.id()),
        }
    }

    /// Phase 1.
    pub fn observe(&mut self, obs: &Observation) -> Result<(), ProtocolError> {
        match self {
            Agent::Hunter(h) => h.handle_observation(obs),
            Agent::Gatherer(g) => {
                g.handle_observation(obs);
                Ok(())
            }
            Agent::Generalist(s) => {
                s.handle_observation(obs);
                Ok(())
            }
        }
    }

    /// Phase 2.
    pub fn announce(&mut self, tick: u32) -> PhaseTwo {
        match self {
            Agent::Hunter(h) => {
                let out = h.poll_announce(tick);
                PhaseTwo {
                    share: out.share,
                    announcement: out.announcement,
                    drop: out.drop,
                }
            }
            Agent::Gatherer(g) => PhaseTwo {
                share: g.poll_share(),
                announcement: None,
                drop: None,
            },
            Agent::Generalist(s) => PhaseTwo {
                share: s.poll_share(),
                announcement: None,
                drop: None,
            },
        }
    }

    /// Phase 3: take in the others' shares (sender order) and the board; a gatherer returns
    /// its readiness message, if it chose a hunter.
    pub fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Option<Readiness> {
        match self {
            Agent::Hunter(h) => {
                for s in shares {
                    h.handle_share(s, tick);
                }
                None
            }
            Agent::Generalist(s) => {
                for sh in shares {
                    s.handle_share(sh, tick);
                }
                None
            }
            Agent::Gatherer(g) => {
                g.handle_board(board);
                g.poll_readiness()
            }
        }
    }

    /// Phase 4 is over (whether or not this agent negotiated): a gatherer forgets a
    /// negotiation that did not end in agreement.
    pub fn end_negotiation(&mut self) {
        if let Agent::Gatherer(g) = self {
            g.end_negotiation();
        }
    }

    /// Phase 5: the step; the same however often it is asked in a tick (see the module doc).
    pub fn step(&mut self, tick: u32) -> Step {
        match self {
            Agent::Hunter(h) => h.poll_step(tick),
            Agent::Gatherer(g) => g.poll_step(),
            Agent::Generalist(s) => s.poll_step(tick),
        }
    }
}

/// Phase 4 for one hunter: hand over the readiness messages (gatherer order), run the bargain or
/// the auction through `peers`, and return the report for the world (if it negotiated) and the
/// number of responses it refused.
pub fn negotiate(
    hunter: &mut Hunter,
    readiness: &mut [Readiness],
    peers: &mut impl Peers,
) -> (Option<NegotiationReport>, u32) {
    let mut refused = 0;
    readiness.sort_by_key(|r| r.gatherer);
    for r in readiness.iter() {
        if hunter.handle_readiness(r).is_err() {
            refused += 1;
        }
    }
    if !hunter.begin_negotiation() {
        return (None, refused);
    }
    while let Some((g, req)) = hunter.poll_request() {
        match peers.request(g, hunter.id(), req) {
            Some(resp) => {
                if hunter.handle_response(g, resp).is_err() {
                    refused += 1;
                    hunter.handle_silence(g);
                }
            }
            None => hunter.handle_silence(g),
        }
    }
    (hunter.take_report(), refused)
}
