//! The in-process transport: every agent's state machine in one process, messages handed over
//! by function call in sender order. This is the deterministic reference the iceoryx2 runtime
//! must match, and the fast path for experiments. With a [`Playbook`] it plays faults at tick
//! boundaries: a lost agent's state is dropped (a fresh one takes its place when it rejoins),
//! an absent one is left alone with its state, and a request to either gets no answer. A step
//! a recording says came too late (a missed move deadline) is made and not handed over, and a
//! gatherer a recording says was lost mid-negotiation answers each hunter only the requests it
//! answered as a process.

use crate::alloc::{AllocError, Registry};
use crate::host::{self, Agent, Peers, Reply};
use crate::playbook::{Playbook, Presence};
use crate::transport::{Announced, Transport, TransportError};
use hgmp_model::explore::Discs;
use hgmp_model::grid::Grid;
use hgmp_model::messages::{
    AgentId, Announcement, HunterRequest, MapShare, NegotiationReport, Observation, Readiness, Step,
};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::sharing::Sharing;
use hgmp_model::world::{TickEvent, World};
use std::sync::Arc;

/// All agents of a mission, in sender order (hunters, then gatherers; or generalists).
#[derive(Debug)]
pub struct InProc {
    agents: Vec<Agent>,
    /// Where each agent stands (all `Here` without faults).
    presence: Vec<Presence>,
    /// This tick's agents whose step the world process did not have in time (a script's
    /// missed move deadlines): made, so that the agent goes on as the late process did, and
    /// not taken, neither its tiles nor its claim nor its message counts.
    late_steps: Vec<AgentId>,
    /// This tick's allowances of a gatherer lost mid-negotiation (`TickEvent::Answered`):
    /// (gatherer, hunter, requests it still answers that hunter), by index within the role.
    allowances: Vec<Allowance>,
    hunters: usize,
    readiness: Vec<Vec<Readiness>>,
    refused: u32,
    /// Every hunter negotiates every tick (an imperfect network).
    every_tick: bool,
    /// The faults played, if any; and what a fresh agent is made of.
    playbook: Option<Playbook>,
    tick: u32,
    fresh: Fresh,
}

/// What a fresh agent (one that rejoins after a loss) is made of.
#[derive(Debug)]
struct Fresh {
    params: Params,
    grid: Arc<Grid>,
    discs: Arc<Discs>,
    sharing: Sharing,
    registry: Registry,
}

impl Fresh {
    fn agent(&self, id: AgentId) -> Agent {
        Agent::hosted_in(
            id,
            &self.params,
            self.grid.clone(),
            self.discs.clone(),
            &self.sharing,
            &self.registry,
        )
    }
}

/// How many more of a hunter's requests of this tick a gatherer answers (then none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Allowance {
    gatherer: u32,
    hunter: u32,
    left: u32,
}

/// The allowances `events` (a tick's, in order) give: one per `TickEvent::Answered`.
fn allowances(events: &[TickEvent]) -> Vec<Allowance> {
    events
        .iter()
        .filter_map(|e| match *e {
            TickEvent::Answered {
                gatherer,
                hunter,
                requests,
            } => Some(Allowance {
                gatherer: gatherer.index,
                hunter: hunter.index,
                left: requests,
            }),
            _ => None,
        })
        .collect()
}

struct GathererPeers<'a> {
    gatherers: &'a mut [Agent],
    presence: &'a [Presence],
    allowances: &'a mut [Allowance],
    refused: &'a mut u32,
}

impl GathererPeers<'_> {
    /// Whether `gatherer` still answers `hunter` this tick: a request within an allowance
    /// uses it up; without an allowance every request is answered.
    fn allowed(&mut self, gatherer: u32, hunter: u32) -> bool {
        match self
            .allowances
            .iter_mut()
            .find(|a| a.gatherer == gatherer && a.hunter == hunter)
        {
            Some(a) if a.left == 0 => false,
            Some(a) => {
                a.left -= 1;
                true
            }
            None => true,
        }
    }
}

impl Peers for GathererPeers<'_> {
    fn request(&mut self, gatherer: u32, from_hunter: u32, req: HunterRequest) -> Reply {
        let here = self
            .presence
            .get(gatherer as usize)
            .is_some_and(|p| p.takes_part_in(4));
        if !here || !self.allowed(gatherer, from_hunter) {
            return Reply::NoAnswer;
        }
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
            presence: vec![Presence::Here(None); agents.len()],
            late_steps: Vec::new(),
            allowances: Vec::new(),
            agents,
            hunters,
            readiness: vec![Vec::new(); hunters],
            refused: 0,
            every_tick: host::talks_every_tick(world.params()),
            playbook: None,
            tick: 0,
            fresh: Fresh {
                params: world.params().clone(),
                grid: world.grid().clone(),
                discs: world.discs().clone(),
                sharing,
                registry: registry.clone(),
            },
        }
    }

    /// Play `playbook`'s faults at tick boundaries (through [`crate::run`]).
    pub fn playing(mut self, playbook: Playbook) -> Self {
        self.playbook = Some(playbook);
        self
    }

    /// Apply what happened to agents (`events`, in order) to their presence.
    fn apply(&mut self, events: &[TickEvent]) {
        for e in events {
            for k in 0..self.agents.len() {
                let id = self.agents[k].id();
                if let Some((presence, fresh)) = self.presence[k].after(id, e) {
                    self.presence[k] = presence;
                    if fresh {
                        self.agents[k] = self.fresh.agent(id);
                    }
                }
            }
        }
    }

    /// Every agent's state machine, in sender order (for tests and observers).
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// Phase 1, from the observations of [`World::observe_into`] (sender order).
    pub fn observe_all(&mut self, observations: &[(AgentId, Observation)]) {
        for ((a, p), (id, obs)) in self.agents.iter_mut().zip(&self.presence).zip(observations) {
            debug_assert_eq!(*id, a.id());
            if p.takes_part_in(1) && a.observe(obs).is_err() {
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
        for (a, p) in self.agents.iter_mut().zip(&self.presence) {
            if p.takes_part_in(2) {
                let two = a.announce(tick);
                out.push(two.share, two.announcement, two.drop);
            }
        }
    }

    /// Phase 4 into `reports` (emptied first), in hunter order.
    pub fn negotiate_into(&mut self, reports: &mut Vec<NegotiationReport>) {
        reports.clear();
        let (hunters, rest) = self.agents.split_at_mut(self.hunters);
        let (hunting, gathering) = self.presence.split_at(self.hunters);
        let mut peers = GathererPeers {
            gatherers: rest,
            presence: gathering,
            allowances: &mut self.allowances,
            refused: &mut self.refused,
        };
        for ((a, inbox), p) in hunters
            .iter_mut()
            .zip(self.readiness.iter_mut())
            .zip(hunting)
        {
            if (inbox.is_empty() && !self.every_tick) || !p.takes_part_in(4) {
                inbox.clear();
                continue;
            }
            if let Agent::Hunter(h) = a {
                let (report, refused) = host::negotiate(h, inbox, &mut peers);
                *peers.refused += refused;
                reports.extend(report);
            }
            inbox.clear();
        }
        for (a, p) in rest.iter_mut().zip(gathering) {
            if p.takes_part_in(4) {
                a.end_negotiation();
            }
        }
    }

    /// Phase 5 into `steps`, one per agent in sender order (the steps' buffers reused).
    pub fn moves_into(&mut self, tick: u32, steps: &mut Vec<(AgentId, Step)>) {
        let mut k = 0;
        for (a, p) in self.agents.iter_mut().zip(&self.presence) {
            if !p.takes_part_in(5) {
                continue;
            }
            let id = a.id();
            if self.late_steps.contains(&id) {
                a.step(tick);
                continue;
            }
            match steps.get_mut(k) {
                Some(slot) => {
                    slot.0 = id;
                    a.step_into(tick, &mut slot.1);
                }
                None => steps.push((id, a.step(tick))),
            }
            k += 1;
        }
        steps.truncate(k);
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
    fn begin_tick(&mut self, tick: u32) -> Result<Vec<TickEvent>, TransportError> {
        self.tick = tick;
        let Some(book) = &mut self.playbook else {
            return Ok(Vec::new());
        };
        let events = book.begin_tick(tick);
        let during = book.during(tick).to_vec();
        self.late_steps = during
            .iter()
            .filter_map(|e| match *e {
                TickEvent::Missed { agent, phase: 5 } => Some(agent),
                _ => None,
            })
            .collect();
        self.allowances = allowances(&during);
        self.apply(&events);
        // A loss the runtime found during the tick: the agent takes part up to its cut.
        self.apply(&during);
        Ok(events)
    }

    fn take_lost(&mut self) -> Vec<TickEvent> {
        for k in 0..self.agents.len() {
            if let Presence::Here(Some(_)) = self.presence[k] {
                self.presence[k] = Presence::Gone;
                self.agents[k] = self.fresh.agent(self.agents[k].id());
            }
        }
        match &self.playbook {
            Some(book) => book.during(self.tick).to_vec(),
            None => Vec::new(),
        }
    }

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
        for (a, p) in self.agents.iter_mut().zip(&self.presence) {
            if !p.takes_part_in(3) {
                continue;
            }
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
            // A lost gatherer's are gone with its state (a replacement process opens a new
            // queue); an absent one's wait in its queue, read when it is back, as a process's.
            if to.is_some_and(|k| matches!(self.presence.get(k), Some(Presence::Gone))) {
                continue;
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Gatherer 1 answered hunter 0 twice before it died, hunter 2 never: hunter 0's third
    /// request and every request of hunter 2 go unanswered; hunter 1, not named, and gatherer
    /// 0 are answered as usual.
    #[test]
    fn an_allowance_answers_the_first_requests_of_the_named_hunters() {
        let (g0, g1) = (AgentId::gatherer(0), AgentId::gatherer(1));
        let events = [
            TickEvent::Answered {
                gatherer: g1,
                hunter: AgentId::hunter(0),
                requests: 2,
            },
            TickEvent::Answered {
                gatherer: g1,
                hunter: AgentId::hunter(2),
                requests: 0,
            },
            TickEvent::Missed {
                agent: g0,
                phase: 3,
            },
        ];
        let mut allowances = allowances(&events);
        assert_eq!(allowances.len(), 2);
        let mut refused = 0;
        let mut peers = GathererPeers {
            gatherers: &mut [],
            presence: &[],
            allowances: &mut allowances,
            refused: &mut refused,
        };
        let asked = [
            (1, 0),
            (1, 1),
            (1, 0),
            (1, 2),
            (1, 0),
            (0, 0),
            (1, 1),
            (1, 0),
        ];
        let answered: Vec<bool> = asked.iter().map(|&(g, h)| peers.allowed(g, h)).collect();
        assert_eq!(
            answered,
            [true, true, true, false, false, true, true, false]
        );
    }
}
