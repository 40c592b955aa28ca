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

use crate::alloc::Registry;
use hgmp_model::error::ProtocolError;
use hgmp_model::explore::Discs;
use hgmp_model::gatherer::Gatherer;
use hgmp_model::generalist::Generalist;
use hgmp_model::grid::Grid;
use hgmp_model::hunter::Hunter;
use hgmp_model::link::ToHunter;
use hgmp_model::messages::{
    AgentId, Announcement, Drop, GathererResponse, HunterRequest, MapShare, NegotiationReport,
    Observation, PeerMessage, Readiness, Role, Step,
};
use hgmp_model::params::Params;
use hgmp_model::sharing::Sharing;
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

/// What came back for one request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reply {
    /// The gatherer's response.
    Said(GathererResponse),
    /// The gatherer took the request, but nothing reaches the hunter (an imperfect network
    /// lost the answer, or the request came too late to be answered).
    Nothing,
    /// No answer: the gatherer could not be reached, refused the request, or was too slow.
    NoAnswer,
}

/// The gatherers a hunter talks to in phase 4.
pub trait Peers {
    fn request(&mut self, gatherer: u32, from_hunter: u32, req: HunterRequest) -> Reply;
}

impl Agent {
    /// The agent with this id, as the mission's parameters make it, sharing nothing with
    /// others (hosts use [`Agent::hosted`]).
    pub fn new(id: AgentId, params: &Params, grid: Arc<Grid>, discs: Arc<Discs>) -> Self {
        Agent::hosted(id, params, grid, discs, &Sharing::new())
    }

    /// The agent with this id, sharing what its host shares between its agents (`sharing`,
    /// made by the host: the in-process transport one for all, an agent process one for its
    /// agent), with the built-in allocators only.
    pub fn hosted(
        id: AgentId,
        params: &Params,
        grid: Arc<Grid>,
        discs: Arc<Discs>,
        sharing: &Sharing,
    ) -> Self {
        Agent::hosted_in(id, params, grid, discs, sharing, &Registry::built_in())
    }

    /// As [`Agent::hosted`], a gatherer with its gatherer-side allocator from `registry`
    /// (which the host checked can run the mission's: [`Registry::check`]).
    pub fn hosted_in(
        id: AgentId,
        params: &Params,
        grid: Arc<Grid>,
        discs: Arc<Discs>,
        sharing: &Sharing,
        registry: &Registry,
    ) -> Self {
        match id.role {
            Role::Hunter => Agent::Hunter(Hunter::hosted(id.index, params, grid, discs, sharing)),
            Role::Gatherer => {
                let mut g = Gatherer::new(id.index, params, grid);
                if let Some(a) = registry.make(params, id.index) {
                    g.plug(a);
                }
                Agent::Gatherer(g)
            }
            Role::Generalist => {
                Agent::Generalist(Generalist::hosted(id.index, params, grid, discs, sharing))
            }
        }
    }

    pub fn id(&self) -> AgentId {
        match self {
            Agent::Hunter(h) => AgentId::hunter(h.id()),
            Agent::Gatherer(g) => AgentId::gatherer(g.id()),
            Agent::Generalist(s) => AgentId::generalist(s.id()),
        }
    }

    /// Its end of the negotiation network (none for generalists, which do not negotiate).
    pub fn link(&self) -> Option<&hgmp_model::link::Link> {
        match self {
            Agent::Hunter(h) => Some(h.link()),
            Agent::Gatherer(g) => Some(g.link()),
            Agent::Generalist(_) => None,
        }
    }

    /// Whether phase 3's map shares mean anything to this agent: an explorer's map, a
    /// gatherer's view of who is in range on a network with a range (`ready` ignores them
    /// otherwise, and a transport need not even read them).
    pub fn reads_shares(&self) -> bool {
        match self {
            Agent::Hunter(_) | Agent::Generalist(_) => true,
            Agent::Gatherer(g) => g.link().comms().range.is_some(),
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
        let reads_shares = self.reads_shares();
        match self {
            Agent::Hunter(h) => {
                h.handle_shares(shares, tick);
                None
            }
            Agent::Generalist(s) => {
                s.handle_shares(shares, tick);
                None
            }
            Agent::Gatherer(g) => {
                if reads_shares {
                    for s in shares {
                        g.handle_share(s);
                    }
                }
                g.handle_board(board);
                g.poll_readiness()
            }
        }
    }

    /// Phase 3, after [`Agent::ready`]: the peer messages a gatherer sent (one a receiver).
    pub fn take_peer_out(&mut self) -> Vec<PeerMessage> {
        match self {
            Agent::Gatherer(g) => g.take_peer_out(),
            _ => Vec::new(),
        }
    }

    /// A peer message sent in tick `sent` reached this agent (a gatherer holds it until due;
    /// anyone else refuses it).
    pub fn receive_peer(&mut self, sent: u32, msg: PeerMessage) -> Result<(), ProtocolError> {
        match self {
            Agent::Gatherer(g) => {
                g.receive_peer(sent, msg);
                Ok(())
            }
            _ => Err(ProtocolError::Unexpected {
                from: AgentId::gatherer(msg.from),
            }),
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
        let mut step = Step::default();
        self.step_into(tick, &mut step);
        step
    }

    /// [`Agent::step`] into `step` (overwritten; its buffer reused).
    pub fn step_into(&mut self, tick: u32, step: &mut Step) {
        match self {
            Agent::Hunter(h) => h.poll_step_into(tick, step),
            Agent::Gatherer(g) => g.poll_step_into(step),
            Agent::Generalist(s) => s.poll_step_into(tick, step),
        }
    }
}

/// Phase 4 for one hunter: hand over the readiness messages that reached it (gatherer order),
/// then rounds of deliveries and requests through `peers` until nothing more is due in this
/// tick (on a perfect network: the whole bargain or auction; on an imperfect one, what is due
/// now of a conversation that may span ticks, SPEC section 12). Returns the report for the
/// world (when a negotiation ended) and the number of messages it refused.
pub fn negotiate(
    hunter: &mut Hunter,
    readiness: &mut [Readiness],
    peers: &mut impl Peers,
) -> (Option<NegotiationReport>, u32) {
    let mut refused = 0;
    let tick = hunter.tick();
    readiness.sort_by_key(|r| r.gatherer);
    for r in readiness.iter() {
        if hunter
            .receive(r.gatherer, tick, ToHunter::Readiness(*r))
            .is_err()
        {
            refused += 1;
        }
    }
    loop {
        while let Some((from, msg)) = hunter.take_due() {
            if hunter.deliver(from, msg).is_err() {
                refused += 1;
            }
        }
        hunter.act();
        let Some((g, req)) = hunter.poll_request() else {
            break;
        };
        match peers.request(g, hunter.id(), req) {
            Reply::Said(resp) => {
                if hunter.receive(g, tick, ToHunter::Response(resp)).is_err() {
                    refused += 1;
                }
            }
            Reply::Nothing => {}
            Reply::NoAnswer => hunter.handle_silence(g),
        }
    }
    (hunter.take_report(), refused)
}

/// Whether every hunter must take part in phase 4 in every tick (an imperfect network: a
/// conversation may be due although no readiness came this tick).
pub fn talks_every_tick(params: &Params) -> bool {
    !params.comms.is_perfect()
}
