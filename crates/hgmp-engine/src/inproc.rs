//! The in-process transport: every agent's state machine in one process, messages handed over
//! by function call in sender order. This is the deterministic reference the iceoryx2 runtime
//! must match, and the fast path for experiments.

use crate::alloc::{AllocError, Registry};
use crate::host::{self, Agent, Peers, Reply};
use crate::transport::{Announced, Transport, TransportError};
use hgmp_model::messages::{
    AgentId, Announcement, HunterRequest, MapShare, NegotiationReport, Observation, Readiness, Step,
};
use hgmp_model::metrics::Report;
use hgmp_model::sharing::Sharing;
use hgmp_model::world::World;

/// All agents of a mission, in sender order (hunters, then gatherers; or generalists).
#[derive(Debug)]
pub struct InProc {
    agents: Vec<Agent>,
    hunters: usize,
    readiness: Vec<Vec<Readiness>>,
    refused: u32,
    /// Every hunter negotiates every tick (an imperfect network).
    every_tick: bool,
}

struct GathererPeers<'a> {
    gatherers: &'a mut [Agent],
    refused: &'a mut u32,
}

impl Peers for GathererPeers<'_> {
    fn request(&mut self, gatherer: u32, from_hunter: u32, req: HunterRequest) -> Reply {
        let Some(Agent::Gatherer(g)) = self.gatherers.get_mut(gatherer as usize) else {
            return Reply::NoAnswer;
        };
        match g.answer(from_hunter, req) {
            Ok(Some(resp)) => Reply::Said(resp),
            Ok(None) => Reply::Nothing,
            Err(_) => {
                *self.refused += 1;
                Reply::NoAnswer
            }
        }
    }
}

impl InProc {
    /// The agents of the world's mission, built from its parameters; they share what one
    /// process can share between its explorers (team maps: one copy of a map they all know).
    /// Built-in allocators only (a user's allocator: [`InProc::with_registry`]).
    pub fn new(world: &World) -> Self {
        Self::build(world, &Registry::built_in())
    }

    /// As [`InProc::new`], the gatherers' allocators from `registry`.
    pub fn with_registry(world: &World, registry: &Registry) -> Result<Self, AllocError> {
        registry.check(world.params())?;
        Ok(Self::build(world, registry))
    }

    fn build(world: &World, registry: &Registry) -> Self {
        let sharing = Sharing::new();
        let agents: Vec<Agent> = world
            .agents()
            .map(|id| {
                Agent::hosted_in(
                    id,
                    world.params(),
                    world.grid().clone(),
                    world.discs().clone(),
                    &sharing,
                    registry,
                )
            })
            .collect();
        let hunters = agents
            .iter()
            .take_while(|a| matches!(a, Agent::Hunter(_)))
            .count();
        InProc {
            agents,
            hunters,
            readiness: vec![Vec::new(); hunters],
            refused: 0,
            every_tick: host::talks_every_tick(world.params()),
        }
    }

    /// Every agent's state machine, in sender order (for tests and observers).
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// Phase 1, from the observations of [`World::observe_into`] (sender order).
    pub fn observe_all(&mut self, observations: &[(AgentId, Observation)]) {
        for (a, (id, obs)) in self.agents.iter_mut().zip(observations) {
            debug_assert_eq!(*id, a.id());
            if a.observe(obs).is_err() {
                self.refused += 1;
            }
        }
    }

    /// Phase 2 into `out` (emptied first; its buffers reused).
    pub fn announce_into(&mut self, tick: u32, out: &mut Announced) {
        let Announced {
            shares,
            announcements,
            drops,
        } = out;
        shares.clear();
        announcements.clear();
        drops.clear();
        for a in &mut self.agents {
            let two = a.announce(tick);
            out.push(two.share, two.announcement, two.drop);
        }
    }

    /// Phase 4 into `reports` (emptied first), in hunter order.
    pub fn negotiate_into(&mut self, reports: &mut Vec<NegotiationReport>) {
        reports.clear();
        let (hunters, rest) = self.agents.split_at_mut(self.hunters);
        let mut peers = GathererPeers {
            gatherers: rest,
            refused: &mut self.refused,
        };
        for (a, inbox) in hunters.iter_mut().zip(self.readiness.iter_mut()) {
            if inbox.is_empty() && !self.every_tick {
                continue;
            }
            if let Agent::Hunter(h) = a {
                let (report, refused) = host::negotiate(h, inbox, &mut peers);
                *peers.refused += refused;
                reports.extend(report);
            }
            inbox.clear();
        }
        for a in rest.iter_mut() {
            a.end_negotiation();
        }
    }

    /// Phase 5 into `steps`, one per agent in sender order (the steps' buffers reused).
    pub fn moves_into(&mut self, tick: u32, steps: &mut Vec<(AgentId, Step)>) {
        steps.truncate(self.agents.len());
        for (k, a) in self.agents.iter_mut().enumerate() {
            let id = a.id();
            match steps.get_mut(k) {
                Some(slot) => {
                    slot.0 = id;
                    a.step_into(tick, &mut slot.1);
                }
                None => steps.push((id, a.step(tick))),
            }
        }
    }

    /// Put `agent` in the place of the agent with its id (a restarted agent, with a fresh
    /// state). False if the mission has no such agent.
    pub fn replace(&mut self, agent: Agent) -> bool {
        match self.agents.iter_mut().find(|a| a.id() == agent.id()) {
            Some(slot) => {
                *slot = agent;
                true
            }
            None => false,
        }
    }
}

impl Transport for InProc {
    fn observe(
        &mut self,
        _tick: u32,
        observations: Vec<(AgentId, Observation)>,
    ) -> Result<(), TransportError> {
        self.observe_all(&observations);
        Ok(())
    }

    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError> {
        let mut out = Announced::default();
        self.announce_into(tick, &mut out);
        Ok(out)
    }

    fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Result<(), TransportError> {
        let mut peers = Vec::new();
        for a in &mut self.agents {
            if let Some(r) = a.ready(tick, board, shares) {
                match self.readiness.get_mut(r.hunter as usize) {
                    Some(inbox) => inbox.push(r),
                    None => self.refused += 1,
                }
            }
            peers.extend(a.take_peer_out());
        }
        // Gatherers' messages to gatherers, after every gatherer chose: read next tick.
        for m in peers {
            let to = m.to.map(|g| self.hunters + g as usize);
            match to.and_then(|k| self.agents.get_mut(k)) {
                Some(a) => {
                    if a.receive_peer(tick, m).is_err() {
                        self.refused += 1;
                    }
                }
                None => self.refused += 1,
            }
        }
        Ok(())
    }

    fn negotiate(&mut self, _tick: u32) -> Result<Vec<NegotiationReport>, TransportError> {
        let mut reports = Vec::new();
        self.negotiate_into(&mut reports);
        Ok(reports)
    }

    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError> {
        let mut steps = Vec::with_capacity(self.agents.len());
        self.moves_into(tick, &mut steps);
        Ok(steps)
    }

    fn finish(&mut self, _report: &Report) -> Result<(), TransportError> {
        Ok(())
    }

    fn refused_messages(&self) -> u32 {
        self.refused
    }
}
