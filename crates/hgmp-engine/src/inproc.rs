//! The in-process transport: every agent's state machine in one process, messages handed over
//! by function call in sender order. This is the deterministic reference the iceoryx2 runtime
//! must match, and the fast path for experiments.

use crate::host::{self, Agent, Peers, Reply};
use crate::transport::{Announced, Transport, TransportError};
use hgmp_model::messages::{
    AgentId, Announcement, HunterRequest, MapShare, NegotiationReport, Observation, Readiness, Step,
};
use hgmp_model::metrics::Report;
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
    /// The agents of the world's mission, built from its parameters.
    pub fn new(world: &World) -> Self {
        let agents: Vec<Agent> = world
            .agents()
            .map(|id| {
                Agent::new(
                    id,
                    world.params(),
                    world.grid().clone(),
                    world.discs().clone(),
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
        for (a, (id, obs)) in self.agents.iter_mut().zip(observations) {
            debug_assert_eq!(id, a.id());
            if a.observe(&obs).is_err() {
                self.refused += 1;
            }
        }
        Ok(())
    }

    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError> {
        let mut out = Announced::default();
        for a in &mut self.agents {
            let two = a.announce(tick);
            out.push(two.share, two.announcement, two.drop);
        }
        Ok(out)
    }

    fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Result<(), TransportError> {
        for a in &mut self.agents {
            if let Some(r) = a.ready(tick, board, shares) {
                match self.readiness.get_mut(r.hunter as usize) {
                    Some(inbox) => inbox.push(r),
                    None => self.refused += 1,
                }
            }
        }
        Ok(())
    }

    fn negotiate(&mut self, _tick: u32) -> Result<Vec<NegotiationReport>, TransportError> {
        let mut reports = Vec::new();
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
        Ok(reports)
    }

    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError> {
        Ok(self
            .agents
            .iter_mut()
            .map(|a| (a.id(), a.step(tick)))
            .collect())
    }

    fn finish(&mut self, _report: &Report) -> Result<(), TransportError> {
        Ok(())
    }

    fn refused_messages(&self) -> u32 {
        self.refused
    }
}
