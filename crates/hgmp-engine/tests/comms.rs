//! The negotiation on an imperfect network (SPEC section 12), agent by agent and over whole
//! missions: a committed gatherer, late readiness regretted, a lost offer timed out as a
//! rejection, a lost bid taken as no bid, range and the in-range board; and, over random
//! configs with latency, loss and range, the task-state invariant, no task assigned to a
//! gatherer that does not know it, and every message accounted for.

mod support;

use hgmp_engine::host::{self, Peers, Reply};
use hgmp_engine::inproc::InProc;
use hgmp_model::comms::{self, BoardScope, Comms, Kind};
use hgmp_model::explore::Discs;
use hgmp_model::gatherer::Gatherer;
use hgmp_model::grid::{Grid, Tile};
use hgmp_model::hunter::Hunter;
use hgmp_model::link::ToHunter;
use hgmp_model::messages::{
    AgentId, Announcement, HunterRequest, MapShare, NegotiationKind, Observation, Readiness,
    Sighting,
};
use hgmp_model::params::{Margins, Params};
use hgmp_model::world::{TaskState, World};
use proptest::prelude::*;
use std::sync::Arc;

/// 20x20, I = 10 and alpha = beta = 1 for both roles (R_c = 10, R_u = 20), with `comms`.
fn params(c: Comms) -> Params {
    let mut p = Params::paper();
    p.grid_width = 20;
    p.grid_height = 20;
    p.hunters = 2;
    p.gatherers = 2;
    p.reward_hunt = 10.0;
    p.reward_gather = 10.0;
    p.reward_extra = 10.0;
    let m = Margins {
        alpha: 1.0,
        beta: 1.0,
    };
    p.hunter_margins = m;
    p.gatherer_margins = m;
    p.comms = c;
    p
}

fn obs(tick: u32, tile: Tile, odometer: f64) -> Observation {
    Observation::plain(tick, tile, odometer)
}

struct Kit {
    p: Params,
    grid: Arc<Grid>,
}

impl Kit {
    fn new(p: Params) -> Self {
        let grid = Arc::new(Grid::open(p.grid_width, p.grid_height, p.connectivity));
        Kit { p, grid }
    }
    fn tile(&self, x: u32, y: u32) -> Tile {
        self.grid.tile(x, y)
    }
    /// Hunter `id` on `tile`, holding `task` (on its own tile) taken at tick 0 at cost 1.
    fn hunter(&self, id: u32, tile: Tile, task: u32) -> Hunter {
        let mut h = Hunter::new(
            id,
            &self.p,
            self.grid.clone(),
            Arc::new(Discs::new(&self.p)),
        );
        let mut o = obs(0, tile, 1.0);
        o.offered = Some(Sighting { task, tile });
        h.handle_observation(&o).unwrap();
        h
    }
    fn gatherer(&self, id: u32, tile: Tile) -> Gatherer {
        let mut g = Gatherer::new(id, &self.p, self.grid.clone());
        g.handle_observation(&obs(0, tile, 0.0));
        g
    }
}

fn ann(hunter: u32, task: u32, tile: Tile) -> Announcement {
    Announcement {
        hunter,
        task,
        tile,
        cost: 1.0,
        first_posted: 0,
    }
}

/// The real gatherers answer; every request is recorded.
struct Real<'a> {
    gatherers: &'a mut [Gatherer],
    asked: Vec<(u32, HunterRequest)>,
}

impl Peers for Real<'_> {
    fn request(&mut self, gatherer: u32, from: u32, req: HunterRequest) -> Reply {
        self.asked.push((gatherer, req));
        match self.gatherers[gatherer as usize].answer(from, req) {
            Ok(Some(r)) => Reply::Said(r),
            Ok(None) => Reply::Nothing,
            Err(_) => Reply::NoAnswer,
        }
    }
}

#[test]
fn a_committed_gatherer_chooses_nobody_else_until_the_timeout() {
    let c = Comms {
        latency_to_hunter: 3,
        timeout: Comms::default_timeout(3, 0),
        ..Comms::perfect()
    };
    let kit = Kit::new(params(c));
    let mut g = kit.gatherer(0, kit.tile(5, 5));
    let (a, b) = (ann(0, 7, kit.tile(6, 5)), ann(1, 8, kit.tile(5, 6)));
    g.handle_board(&[a]);
    assert_eq!(g.poll_readiness().map(|r| r.hunter), Some(0));
    for tick in 1..c.timeout {
        g.handle_observation(&obs(tick, kit.tile(5, 5), 0.0));
        g.handle_board(&[a, b]);
        assert_eq!(
            g.poll_readiness(),
            None,
            "tick {tick}: still committed to hunter 0"
        );
    }
    // Nothing came back for `timeout` ticks: free again.
    g.handle_observation(&obs(c.timeout, kit.tile(5, 5), 0.0));
    g.handle_board(&[b]);
    assert_eq!(g.poll_readiness().map(|r| r.hunter), Some(1));
    assert_eq!(g.link().tally.timeouts, 1);
}

#[test]
fn readiness_that_comes_late_gets_a_regret() {
    let c = Comms {
        latency_to_hunter: 1,
        timeout: Comms::default_timeout(1, 0),
        ..Comms::perfect()
    };
    let kit = Kit::new(params(c));
    let tile = kit.tile(8, 8);
    let mut h = kit.hunter(0, tile, 7);
    let mut gs = vec![
        kit.gatherer(0, kit.tile(8, 9)),
        kit.gatherer(1, kit.tile(9, 8)),
    ];
    // Tick 0: gatherer 0 is ready; it reaches the hunter in tick 1.
    gs[0].handle_board(&[ann(0, 7, tile)]);
    let mut early: Vec<Readiness> = gs[0].poll_readiness().into_iter().collect();
    let mut peers = Real {
        gatherers: &mut gs,
        asked: Vec::new(),
    };
    let (report, _) = host::negotiate(&mut h, &mut early, &mut peers);
    assert!(
        report.is_none() && peers.asked.is_empty(),
        "nothing due yet"
    );
    // Tick 1: the bargain with gatherer 0 begins; gatherer 1 chooses the hunter now.
    h.handle_observation(&obs(1, tile, 1.0)).unwrap();
    for g in peers.gatherers.iter_mut() {
        g.handle_observation(&obs(1, g.tile(), 0.0));
    }
    peers.gatherers[1].handle_board(&[ann(0, 7, tile)]);
    let mut late: Vec<Readiness> = peers.gatherers[1].poll_readiness().into_iter().collect();
    let _ = host::negotiate(&mut h, &mut late, &mut peers);
    assert!(matches!(
        peers.asked[0],
        (0, HunterRequest::Offer { index: 0, .. })
    ));
    // Tick 2: gatherer 1's readiness arrives during the bargain: a regret.
    h.handle_observation(&obs(2, tile, 1.0)).unwrap();
    let _ = host::negotiate(&mut h, &mut Vec::new(), &mut peers);
    assert!(
        peers
            .asked
            .contains(&(1, HunterRequest::Regret { task: 7 })),
        "{:?}",
        peers.asked
    );
    assert_eq!(h.link().tally.kinds[Kind::Readiness as usize].late, 1);
}

#[test]
fn a_lost_offer_times_out_as_a_rejection() {
    let c = Comms {
        loss: 0.99,
        ..Comms::perfect()
    };
    let kit = Kit::new(params(c));
    let tile = kit.tile(3, 3);
    let mut h = kit.hunter(0, tile, 4);
    let mut gs: Vec<Gatherer> = vec![kit.gatherer(0, tile), kit.gatherer(1, tile)];
    let mut peers = Real {
        gatherers: &mut gs,
        asked: Vec::new(),
    };
    // The readiness is handed over directly (as if it had got through).
    h.receive(
        0,
        0,
        ToHunter::Readiness(Readiness {
            gatherer: 0,
            hunter: 0,
            task: 4,
        }),
    )
    .unwrap();
    let mut reports = Vec::new();
    for tick in 0..6 {
        if tick > 0 {
            h.handle_observation(&obs(tick, tile, 1.0)).unwrap();
        }
        let (r, refused) = host::negotiate(&mut h, &mut Vec::new(), &mut peers);
        assert_eq!(refused, 0);
        reports.extend(r.map(|r| (tick, r)));
    }
    assert!(peers.asked.is_empty(), "every offer was lost");
    let [(tick, r)] = &reports[..] else {
        panic!("one report: {reports:?}")
    };
    // Three offers, one a tick, each taken as rejected when its reply was overdue.
    assert_eq!(*tick, 3);
    assert_eq!((r.offers_sent, r.offers_rejected), (3, 3));
    assert!(r.agreement.is_none());
    assert_eq!(
        h.held_task(),
        Some(4),
        "no agreement: the hunter keeps the task"
    );
}

#[test]
fn a_lost_bid_is_no_bid() {
    let c = Comms {
        loss: 0.5,
        ..Comms::perfect()
    };
    let (h0, g0, g1) = (
        AgentId::hunter(0),
        AgentId::gatherer(0),
        AgentId::gatherer(1),
    );
    let kept = |seed, tick, from, to, seq| comms::uniform(seed, tick, from, to, seq) >= 0.5;
    // A seed where both readiness messages and both bid requests get through, gatherer 0's
    // bid is lost and gatherer 1's is not.
    let seed = (0..10_000u64)
        .find(|&s| {
            kept(s, 0, g0, h0, 0)
                && kept(s, 0, g1, h0, 0)
                && kept(s, 0, h0, g0, 0)
                && kept(s, 0, h0, g1, 1)
                && !kept(s, 0, g0, h0, 1)
                && kept(s, 0, g1, h0, 1)
        })
        .expect("such a seed");
    let mut p = params(c);
    p.seed = seed;
    let kit = Kit::new(p);
    let tile = kit.tile(10, 10);
    let mut h = kit.hunter(0, tile, 9);
    let mut gs = vec![
        kit.gatherer(0, kit.tile(10, 11)),
        kit.gatherer(1, kit.tile(11, 10)),
    ];
    let mut ready = Vec::new();
    for g in gs.iter_mut() {
        g.handle_board(&[ann(0, 9, tile)]);
        ready.extend(g.poll_readiness());
    }
    assert_eq!(ready.len(), 2);
    let mut peers = Real {
        gatherers: &mut gs,
        asked: Vec::new(),
    };
    let (r, _) = host::negotiate(&mut h, &mut ready, &mut peers);
    assert!(r.is_none(), "waiting for gatherer 0's bid");
    h.handle_observation(&obs(1, tile, 1.0)).unwrap();
    let (r, _) = host::negotiate(&mut h, &mut Vec::new(), &mut peers);
    let r = r.expect("the auction is settled when the bid is overdue");
    assert_eq!(r.kind, NegotiationKind::Auction);
    assert_eq!(r.participants, vec![0, 1]);
    // One valid bid is too few for a second price: no agreement.
    assert!(r.agreement.is_none());
    assert_eq!(h.link().tally.timeouts, 1);
}

#[test]
fn messages_beyond_range_are_not_delivered_and_the_board_can_be_in_range() {
    let mut c = Comms {
        range: Some(5.0),
        ..Comms::perfect()
    };
    let kit = Kit::new(params(c));
    let (near, far) = (kit.tile(2, 0), kit.tile(10, 0));
    let share = |hunter, tile| MapShare {
        from: AgentId::hunter(hunter),
        tile,
        target: None,
    };
    let mut g = kit.gatherer(0, kit.tile(0, 0));
    g.handle_share(&share(0, far));
    g.handle_share(&share(1, near));
    // Global board: the far hunter's task is chosen (older), but the readiness cannot reach it.
    let (a_far, a_near) = (
        Announcement {
            first_posted: 0,
            ..ann(0, 1, kit.tile(9, 0))
        },
        Announcement {
            first_posted: 1,
            ..ann(1, 2, kit.tile(3, 0))
        },
    );
    g.handle_board(&[a_far, a_near]);
    assert_eq!(g.poll_readiness(), None);
    assert_eq!(
        g.link().tally.kinds[Kind::Readiness as usize].out_of_range,
        1
    );
    // In-range board: only the near hunter is considered.
    c.board = BoardScope::InRange;
    let kit = Kit::new(params(c));
    let mut g = kit.gatherer(0, kit.tile(0, 0));
    g.handle_share(&share(0, far));
    g.handle_share(&share(1, near));
    g.handle_board(&[a_far, a_near]);
    assert_eq!(g.poll_readiness().map(|r| r.hunter), Some(1));
}

fn imperfect() -> impl Strategy<Value = Params> {
    (
        support::missions::params(),
        0u32..4,
        0u32..4,
        prop_oneof![Just(0.0), 0.0f64..0.6],
        prop_oneof![Just(None), (3.0f64..40.0).prop_map(Some)],
        prop::bool::ANY,
        0u32..3,
    )
        .prop_map(|(mut p, lh, lg, loss, range, in_range, extra)| {
            p.scheme = hgmp_model::params::Scheme::HunterGatherer;
            p.perpetual = true;
            p.comms = Comms {
                latency_to_hunter: lh,
                latency_to_gatherer: lg,
                loss,
                range,
                board: if in_range && range.is_some() {
                    BoardScope::InRange
                } else {
                    BoardScope::Global
                },
                timeout: Comms::default_timeout(lh, lg) + extra,
            };
            p
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn missions_on_imperfect_networks_keep_every_rule(p in imperfect()) {
        // Every one of the cases is a mission (proptest draws again for a refused config).
        let world = World::new(&p);
        prop_assume!(world.is_ok(), "a refused config");
        let mut world = world.unwrap();
        world.check_every_tick(true);
        let mut t = InProc::new(&world);
        let mut unknown = None;
        let report = hgmp_engine::mission::run_inspected(&mut world, &mut t, |w, t: &InProc| {
            // No task is assigned to a gatherer that does not have it in its plan.
            for task in w.tasks() {
                if let TaskState::Assigned { agent } = task.state
                    && agent.role == hgmp_model::messages::Role::Gatherer
                {
                    let knows = t.agents().iter().any(|a| matches!(a,
                        host::Agent::Gatherer(g) if g.id() == agent.index
                            && g.plan().iter().any(|e| e.task == task.id)));
                    if !knows && unknown.is_none() {
                        unknown = Some((w.tick(), task.id, agent));
                    }
                }
            }
        })
        .expect("in-process missions cannot fail");
        prop_assert_eq!(unknown, None);
        prop_assert_eq!(report.tasks.invariant_breaks, 0);
        prop_assert_eq!(report.tasks.lost, 0);
        prop_assert_eq!(report.tasks.duplicated, 0);
        prop_assert_eq!(report.mission.invalid_messages, 0);
        let c = report.mission.comms.expect("a comms section");
        if p.comms.is_perfect() {
            // Everything arrives in the phase it is sent in.
            let k = c.total;
            prop_assert_eq!((k.late, k.lost, k.out_of_range, k.in_flight), (0, 0, 0, 0));
            prop_assert_eq!((c.timeouts, c.voided), (0, 0));
            prop_assert_eq!(k.sent, k.delivered);
            prop_assert!(k.sent > 0 || report.mission.agreements == 0);
            return Ok(());
        }
        // Messages sent = delivered + late + lost + out of range + still on their way, and
        // those on their way are the ones the hunters still hold.
        let on_their_way: usize = t.agents().iter().map(|a| match a {
            host::Agent::Hunter(h) => h.in_flight(),
            _ => 0,
        }).sum();
        let k = c.total;
        prop_assert_eq!(k.sent, k.delivered + k.late + k.lost + k.out_of_range + k.in_flight);
        prop_assert_eq!(k.in_flight as usize, on_their_way);
        if p.comms.loss == 0.0 {
            prop_assert_eq!(k.lost, 0);
        }
        if p.comms.range.is_none() {
            prop_assert_eq!(k.out_of_range, 0);
        }
    }
}
