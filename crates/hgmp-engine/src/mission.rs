//! The world's tick loop: the five phases of SPEC section 7 over any [`Transport`], the same
//! loop for the in-process engine and the world-server process.

use crate::inproc::InProc;
use crate::transport::{Transport, TransportError};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::{World, WorldError};
use thiserror::Error;

/// Why a mission could not run to its end.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EngineError {
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Transport(#[from] TransportError),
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
    while !world.finished() {
        let tick = world.tick();
        for id in transport.begin_tick(tick)? {
            // Refused (and counted) if the world did not know it lost.
            let _ = world.handle_agent_rejoined(id);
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
        for id in transport.take_lost() {
            world.handle_agent_lost(id);
        }
        world.end_tick();
        on_tick(world, transport);
    }
    let mut report = world.report();
    report.mission.invalid_messages += transport.refused_messages();
    transport.finish(&report)?;
    Ok(report)
}

/// A whole mission in this process: a pure function of the parameters (seed included).
/// The fast path of experiments: the invariant is not checked at every tick.
pub fn run_inproc(params: &Params) -> Result<Report, EngineError> {
    let mut world = World::new(params)?;
    let mut transport = InProc::new(&world);
    run(&mut world, &mut transport, |_| {})
}

/// As [`run_inproc`], with `on_tick` called after every tick, and the task-state invariant
/// checked at every tick (as the world process does; `hgmp run`).
pub fn run_inproc_observed(
    params: &Params,
    on_tick: impl FnMut(&World),
) -> Result<Report, EngineError> {
    let mut world = World::new(params)?;
    world.check_every_tick(true);
    let mut transport = InProc::new(&world);
    run(&mut world, &mut transport, on_tick)
}

/// One line per tick, `tick digest` (hex), as `--digests` writes it.
pub fn digest_line(world: &World) -> String {
    format!("{} {:016x}\n", world.tick() - 1, world.digest())
}
