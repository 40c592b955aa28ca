//! The world's tick loop: the five phases of SPEC section 7 over any [`Transport`], the same
//! loop for the in-process engine and the world-server process.

use crate::alloc::{AllocError, Registry};
use crate::inproc::InProc;
use crate::playbook::Playbook;
use crate::transport::{Announced, Transport, TransportError};
use hgmp_model::fault_plan::FaultPlan;
use hgmp_model::faults::Cut;
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::{Noticed, TickEvent, World, WorldError};
use thiserror::Error;

/// Why a mission could not run to its end.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EngineError {
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(transparent)]
    Alloc(#[from] AllocError),
}

/// Run the world's mission over `transport` to its end. `on_tick` sees the world after every
/// tick (progress bars, digests, invariant checks in tests).
pub fn run(
    world: &mut World,
    transport: &mut impl Transport,
    mut on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    run_inspected(world, transport, |w, _| on_tick(w))
}

/// As [`run`], with `on_tick` seeing the transport too (an observer that draws what the agents
/// plan, e.g. the gatherers' paths of the in-process transport). It must not change anything.
pub fn run_inspected<T: Transport>(
    world: &mut World,
    transport: &mut T,
    mut on_tick: impl FnMut(&World, &T),
) -> Result<Report, EngineError> {
    let mut late = Vec::new();
    while !world.finished() {
        let tick = world.tick();
        for e in transport.begin_tick(tick)? {
            play(world, &e, &mut late);
        }
        transport.observe(tick, world.observe())?;
        let said = transport.announce(tick)?;
        for a in &said.announcements {
            // A refused message is counted by the world; the mission goes on.
            let _ = world.handle_announcement(a);
        }
        for d in &said.drops {
            let _ = world.handle_drop(d);
        }
        transport.ready(tick, world.board(), &said.shares)?;
        for r in transport.negotiate(tick)? {
            let _ = world.handle_report(&r);
        }
        for (id, step) in transport.moves(tick)? {
            let _ = world.handle_step(id, &step);
        }
        for e in transport.take_lost() {
            play(world, &e, &mut late);
        }
        for (id, cut) in late.drain(..) {
            world.handle_agent_lost_as(id, cut, Noticed::Plan);
        }
        world.end_tick();
        on_tick(world, transport);
    }
    let mut report = world.report();
    report.mission.invalid_messages += transport.refused_messages();
    transport.finish(&report)?;
    Ok(report)
}

/// What happened to an agent, played on the world; a planned loss during the tick goes into
/// `late`, for the end of the tick.
pub(crate) fn play(world: &mut World, e: &TickEvent, late: &mut Vec<(AgentId, Cut)>) {
    match *e {
        TickEvent::Played(p) => {
            if let Some(cut) = world.play(&p) {
                late.push((p.agent, cut));
            }
        }
        TickEvent::Lost {
            agent,
            cut,
            noticed,
        } => {
            world.handle_agent_lost_as(agent, cut, noticed);
        }
        TickEvent::Rejoined { agent, restarted } => {
            // Refused (and counted) if the world did not know it lost.
            let _ = world.handle_agent_rejoined_as(agent, restarted);
        }
        TickEvent::Missed { agent, phase } => world.note_missed(agent, phase),
        TickEvent::Answered {
            gatherer,
            hunter,
            requests,
        } => world.note_answered(gatherer, hunter, requests),
    }
}

/// [`run_inspected`] over the in-process transport, with what the phases hand over kept in
/// buffers that live for the whole mission instead of vectors made and dropped every tick. The
/// same calls in the same order: the transport's `begin_tick`, `take_lost` and `finish` do
/// nothing in-process, so they are left out (`tests::local_loop_is_the_generic_loop`).
fn run_local(
    world: &mut World,
    transport: &mut InProc,
    mut on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    let mut observations = Vec::new();
    let mut said = Announced::default();
    let mut reports = Vec::new();
    let mut steps = Vec::new();
    while !world.finished() {
        let tick = world.tick();
        world.observe_into(&mut observations);
        transport.observe_all(&observations);
        transport.announce_into(tick, &mut said);
        for a in &said.announcements {
            let _ = world.handle_announcement(a);
        }
        for d in &said.drops {
            let _ = world.handle_drop(d);
        }
        transport.ready(tick, world.board(), &said.shares)?;
        transport.negotiate_into(&mut reports);
        for r in &reports {
            let _ = world.handle_report(r);
        }
        transport.moves_into(tick, &mut steps);
        for (id, step) in &steps {
            let _ = world.handle_step(*id, step);
        }
        world.end_tick();
        on_tick(world);
    }
    let mut report = world.report();
    report.mission.invalid_messages += transport.refused_messages();
    Ok(report)
}

/// A whole mission in this process: a pure function of the parameters (seed included).
/// The fast path of experiments: the invariant is not checked at every tick.
pub fn run_inproc(params: &Params) -> Result<Report, EngineError> {
    run_inproc_in(params, &Registry::built_in())
}

/// As [`run_inproc`], with the allocators of `registry`.
pub fn run_inproc_in(params: &Params, registry: &Registry) -> Result<Report, EngineError> {
    let mut world = World::new(params)?;
    let mut transport = InProc::with_registry(&world, registry)?;
    run_local(&mut world, &mut transport, |_| {})
}

/// As [`run_inproc`], with `on_tick` called after every tick, and the task-state invariant
/// checked at every tick (as the world process does; `hgmp run`).
pub fn run_inproc_observed(
    params: &Params,
    on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    run_inproc_observed_in(params, &Registry::built_in(), on_tick)
}

/// As [`run_inproc_observed`], with the allocators of `registry`.
pub fn run_inproc_observed_in(
    params: &Params,
    registry: &Registry,
    on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    let mut world = World::new(params)?;
    world.check_every_tick(true);
    let mut transport = InProc::with_registry(&world, registry)?;
    run_local(&mut world, &mut transport, on_tick)
}

/// As [`run_inproc_observed`], playing `plan`'s faults and restarts at their ticks (the
/// multi-process runtime plays the same plan on its processes).
pub fn run_inproc_faulted(
    params: &Params,
    plan: FaultPlan,
    on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    run_inproc_faulted_in(params, &Registry::built_in(), plan, on_tick)
}

/// As [`run_inproc_faulted`], with the allocators of `registry`.
pub fn run_inproc_faulted_in(
    params: &Params,
    registry: &Registry,
    plan: FaultPlan,
    on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    let mut world = World::new(params)?;
    world.check_every_tick(true);
    let mut transport = InProc::with_registry(&world, registry)?.playing(Playbook::Plan(plan));
    run(&mut world, &mut transport, on_tick)
}

/// One line per tick, `tick digest` (hex), as `--digests` writes it.
pub fn digest_line(world: &World) -> String {
    format!("{} {:016x}\n", world.tick() - 1, world.digest())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-process loop with its buffers gives the generic loop's missions: every tick's
    /// digest and the report, on configurations that reach every phase (negotiation, drops,
    /// generalists, an imperfect network, obstacles, a non-perpetual end).
    #[test]
    fn local_loop_is_the_generic_loop() {
        let mut cases = Vec::new();
        for seed in 0..3 {
            let mut p = Params::paper();
            p.seed = seed;
            p.iterations = 300;
            cases.push(p.clone());
            let mut single = p.clone();
            single.scheme = hgmp_model::params::Scheme::SingleType;
            cases.push(single);
            let mut lossy = p.clone();
            lossy.comms.latency_to_hunter = 2;
            lossy.comms.loss = 0.2;
            lossy.comms.timeout = 4;
            cases.push(lossy);
            let mut blocked = p.clone();
            blocked.obstacles = hgmp_model::params::Obstacles::Random { density: 0.2 };
            blocked.speed_hunter = 2;
            cases.push(blocked);
            let mut once = p;
            once.perpetual = false;
            once.tasks = 5;
            cases.push(once);
        }
        for p in &cases {
            let (mut generic, mut local) = (Vec::new(), Vec::new());
            let mut world = World::new(p).unwrap();
            let mut t = InProc::new(&world);
            let a = run(&mut world, &mut t, |w| generic.push(w.digest())).unwrap();
            let mut world = World::new(p).unwrap();
            let mut t = InProc::new(&world);
            let b = run_local(&mut world, &mut t, |w| local.push(w.digest())).unwrap();
            assert_eq!(generic, local);
            assert_eq!(
                serde_json::to_string(&a).unwrap(),
                serde_json::to_string(&b).unwrap()
            );
        }
    }
}
