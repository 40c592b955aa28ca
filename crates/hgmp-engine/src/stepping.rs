//! A mission in this process advanced one tick at a time by its caller, who may choose the move
//! of some agents (a learning policy) in place of the step their scheme chose. Everything else,
//! sensing, announcing and negotiating, stays the model's; with no move chosen, a mission here
//! is the mission of [`crate::run_inproc`], tick for tick (`tests/stepping.rs`), and with a
//! fault plan ([`Stepper::playing`]) the mission of [`crate::run_inproc_faulted`].

use crate::alloc::Registry;
use crate::host::Agent;
use crate::inproc::InProc;
use crate::mission::EngineError;
use crate::playbook::Playbook;
use crate::transport::{Announced, Transport};
use hgmp_model::fault_plan::FaultPlan;
use hgmp_model::faults::Cut;
use hgmp_model::grid::Tile;
use hgmp_model::messages::{AgentId, NegotiationReport, Observation, Role, Step};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::World;

/// A mission stopped between phase 4 and phase 5 of its current tick: every agent has observed,
/// announced and negotiated, and its own step is known; the caller may replace the moves of
/// some agents, then [`Stepper::advance`] applies the steps and runs the next tick up to the
/// same point. The buffers of the phases live as long as the mission.
#[derive(Debug)]
pub struct Stepper {
    world: World,
    agents: InProc,
    observations: Vec<(AgentId, Observation)>,
    said: Announced,
    reports: Vec<NegotiationReport>,
    /// This tick's steps, in sender order: the agents' own, or the moves chosen for them.
    steps: Vec<(AgentId, Step)>,
    /// The plan's losses within this tick, made at its end (as [`crate::run`] makes them).
    late: Vec<(AgentId, Cut)>,
}

/// Why a chosen move was not taken: the agent stays instead.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refused {
    /// No agent in that slot.
    NoAgent,
    /// The tile is off the grid, blocked, or not a neighbour of the agent's.
    NotANeighbour,
    /// A hunter holding a task stays until it hands it over or drops it (SPEC section 6).
    Holding,
}

impl Stepper {
    /// The mission of `params`, stopped at the moves of its first tick (or finished, for a
    /// mission of no ticks). Built-in allocators only (a user's: [`Stepper::new_in`]).
    pub fn new(params: &Params) -> Result<Self, EngineError> {
        Self::new_in(params, &Registry::built_in())
    }

    /// As [`Stepper::new`], the gatherers' allocators from `registry` (as
    /// [`crate::run_inproc_in`]).
    pub fn new_in(params: &Params, registry: &Registry) -> Result<Self, EngineError> {
        Self::playing(params, registry, None)
    }

    /// As [`Stepper::new_in`], playing `plan`'s faults and restarts at their ticks (none: no
    /// fault), as [`crate::run_inproc_faulted_in`] plays them: a lost agent takes no part from
    /// its cut, has no step to replace, and comes back fresh by its restart rule.
    pub fn playing(
        params: &Params,
        registry: &Registry,
        plan: Option<FaultPlan>,
    ) -> Result<Self, EngineError> {
        let world = World::new(params)?;
        let mut agents = InProc::with_registry(&world, registry)?;
        if let Some(plan) = plan {
            agents = agents.playing(Playbook::Plan(plan));
        }
        let mut s = Stepper {
            world,
            agents,
            observations: Vec::new(),
            said: Announced::default(),
            reports: Vec::new(),
            steps: Vec::new(),
            late: Vec::new(),
        };
        if !s.world.finished() {
            s.begin_tick();
        }
        Ok(s)
    }

    /// Check the task-state invariant at the end of every tick, as `hgmp run` does (counted in
    /// the report's `tasks.invariant_breaks`; about 15% slower).
    pub fn check_every_tick(&mut self, on: bool) {
        self.world.check_every_tick(on);
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The agents' state machines, in sender order (the world's slots).
    pub fn agents(&self) -> &[Agent] {
        self.agents.agents()
    }

    /// True once the mission is over: there is no tick to advance.
    pub fn finished(&self) -> bool {
        self.world.finished()
    }

    /// The steps of this tick, in sender order: the agents' own until a move replaces one
    /// (an agent a fault took out of the tick has none).
    pub fn steps(&self) -> &[(AgentId, Step)] {
        &self.steps
    }

    /// The agent in `slot` (sender order) moves to `to` in this tick, or stays (`None`),
    /// instead of taking its own step; what else its step says (a gatherer's claim, the
    /// message counts) is kept. An illegal move is refused and the agent stays.
    pub fn choose_move(&mut self, slot: usize, to: Option<Tile>) -> Result<(), Refused> {
        let Some(id) = self.agents.agents().get(slot).map(Agent::id) else {
            return Err(Refused::NoAgent);
        };
        // An agent lost (or cut before its move) this tick has no step to replace.
        let Some((id, step)) = self.steps.iter_mut().find(|(a, _)| *a == id) else {
            return Err(Refused::NoAgent);
        };
        step.tiles.clear();
        let Some(to) = to else {
            return Ok(());
        };
        let Some(from) = self.world.position(*id) else {
            return Err(Refused::NoAgent);
        };
        if id.role == Role::Hunter && holding(&self.agents.agents()[slot]).is_some() {
            return Err(Refused::Holding);
        }
        if from == to || self.world.grid().step_cost(from, to).is_none() {
            return Err(Refused::NotANeighbour);
        }
        step.tiles.push(to);
        Ok(())
    }

    /// Phase 5 of this tick with the steps as they are, the end of the tick (`on_tick` sees
    /// the world then, as [`crate::run`]'s does), and the next tick up to its moves. Nothing
    /// happens once the mission is finished.
    pub fn advance(&mut self, on_tick: impl FnOnce(&World)) {
        if self.world.finished() {
            return;
        }
        for (id, step) in &self.steps {
            // A refused step is counted by the world; the mission goes on.
            let _ = self.world.handle_step(*id, step);
        }
        for e in self.agents.take_lost() {
            crate::mission::play(&mut self.world, &e, &mut self.late);
        }
        for (id, cut) in self.late.drain(..) {
            self.world
                .handle_agent_lost_as(id, cut, hgmp_model::world::Noticed::Plan);
        }
        self.world.end_tick();
        on_tick(&self.world);
        if !self.world.finished() {
            self.begin_tick();
        }
    }

    /// The report of the mission so far (complete once it is finished), as
    /// [`crate::run_inproc`] gives it.
    pub fn report(&self) -> Report {
        let mut report = self.world.report();
        report.mission.invalid_messages += self.agents.refused_messages();
        report
    }

    /// Phases 1 to 4 of the world's current tick, and every agent's own step: the calls of
    /// the in-process loop (`mission.rs`), in its order.
    fn begin_tick(&mut self) {
        let tick = self.world.tick();
        // In-process, the start of a tick cannot fail; without a plan it plays nothing.
        for e in self.agents.begin_tick(tick).unwrap_or_default() {
            crate::mission::play(&mut self.world, &e, &mut self.late);
        }
        self.world.observe_into(&mut self.observations);
        self.agents.observe_all(&self.observations);
        self.agents.announce_into(tick, &mut self.said);
        for a in &self.said.announcements {
            let _ = self.world.handle_announcement(a);
        }
        for d in &self.said.drops {
            let _ = self.world.handle_drop(d);
        }
        let board = self.world.board();
        // In-process, phase 3 cannot fail.
        let _ = self.agents.ready(tick, board, &self.said.shares);
        self.agents.negotiate_into(&mut self.reports);
        for r in &self.reports {
            let _ = self.world.handle_report(r);
        }
        self.agents.moves_into(tick, &mut self.steps);
    }
}

/// The task an agent holds: a hunter's until it hands it over or drops it, the task a
/// generalist claimed; none for a gatherer.
pub fn holding(agent: &Agent) -> Option<u32> {
    match agent {
        Agent::Hunter(h) => h.held_task(),
        Agent::Generalist(g) => g.claim().map(|s| s.task),
        Agent::Gatherer(_) => None,
    }
}

/// The tasks in an agent's plan, in the order it will gather them (a gatherer's queue; a
/// generalist's claimed task), with their tiles.
pub fn plan(agent: &Agent) -> impl Iterator<Item = (u32, Tile)> + '_ {
    let (queue, claim) = match agent {
        Agent::Gatherer(g) => (g.plan(), None),
        Agent::Generalist(g) => (&[][..], g.claim()),
        Agent::Hunter(_) => (&[][..], None),
    };
    queue
        .iter()
        .map(|e| (e.task, e.tile))
        .chain(claim.map(|s| (s.task, s.tile)))
}
