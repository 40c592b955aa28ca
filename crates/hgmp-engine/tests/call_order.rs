//! The call-order rules of `hgmp_engine::host` that the transports rely on: asking an agent
//! for its step twice in a tick (the fused phases of the iceoryx2 runtime) gives the same step
//! and changes nothing; and running the phases through `host` by hand is the in-process
//! engine's mission, digest for digest.

use hgmp_engine::host::Agent;
use hgmp_model::params::Params;
use hgmp_model::world::World;

/// The paper's mission through `host` by hand, without negotiation rounds but with every
/// other phase, asking each agent's step `asks` times per tick; the digests.
fn digests(params: &Params, asks: usize) -> Vec<u64> {
    let mut world = World::new(params).unwrap();
    let mut agents: Vec<Agent> = world
        .agents()
        .map(|id| Agent::new(id, params, world.grid().clone(), world.discs().clone()))
        .collect();
    let mut out = Vec::new();
    while !world.finished() {
        let tick = world.tick();
        for ((_, obs), a) in world.observe().into_iter().zip(agents.iter_mut()) {
            a.observe(&obs).unwrap();
        }
        let mut shares = Vec::new();
        for a in agents.iter_mut() {
            let two = a.announce(tick);
            shares.push(two.share);
            if let Some(ann) = &two.announcement {
                let _ = world.handle_announcement(ann);
            }
            if let Some(d) = &two.drop {
                let _ = world.handle_drop(d);
            }
        }
        let board = world.board().to_vec();
        for a in agents.iter_mut() {
            // Readiness goes unanswered here: no negotiation, as in a tick nobody is ready.
            let _ = a.ready(tick, &board, &shares);
            a.end_negotiation();
        }
        for a in agents.iter_mut() {
            let first = a.step(tick);
            for _ in 1..asks {
                assert_eq!(a.step(tick), first, "{} in tick {tick}", a.id());
            }
            let _ = world.handle_step(a.id(), &first);
        }
        world.end_tick();
        out.push(world.digest());
    }
    out
}

#[test]
fn asking_for_the_step_twice_changes_nothing() {
    for seed in 0..3 {
        let mut p = Params::paper();
        p.seed = seed;
        p.iterations = 300;
        assert_eq!(digests(&p, 1), digests(&p, 3), "seed {seed}");
    }
}
