//! Shared builders for the model's integration tests: small parameters and grids, hand-made
//! observations, a driver for one hunter's phases 2-4, and a five-phase tick over real agents.
#![allow(dead_code)]

use hgmp_model::explore::Discs;
use hgmp_model::gatherer::Gatherer;
use hgmp_model::grid::{Grid, Tile};
use hgmp_model::hunter::Hunter;
use hgmp_model::messages::{
    AgentId, Announcement, GathererResponse, HunterRequest, NegotiationReport, Observation,
    Readiness, Role, Sighting, Step,
};
use hgmp_model::params::{Margins, Params};
use hgmp_model::world::World;
use std::sync::Arc;

/// Absolute tolerance for comparing shares computed in floating point.
pub const EPS: f64 = 1e-12;

pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= EPS
}

/// The paper's parameters on a 20x20 open grid with every incentive I = 10 and every
/// alpha = beta = 1, so that R_c = 10 and R_u = 20 for both roles (costs are easy to place).
pub fn unit_params() -> Params {
    let mut p = Params::paper();
    p.grid_width = 20;
    p.grid_height = 20;
    p.reward_hunt = 10.0;
    p.reward_gather = 10.0;
    p.reward_extra = 10.0;
    p.hunter_margins = Margins {
        alpha: 1.0,
        beta: 1.0,
    };
    p.gatherer_margins = Margins {
        alpha: 1.0,
        beta: 1.0,
    };
    p
}

/// A 12x12 world of 2 hunters, 2 gatherers and 4 tasks, agents anywhere, in which every free
/// hunter is offered a task at tick 0 (for the world's own rules).
pub fn small_world(seed: u64) -> Params {
    let mut p = Params::paper();
    p.grid_width = 12;
    p.grid_height = 12;
    p.hunters = 2;
    p.gatherers = 2;
    p.tasks = 4;
    p.start = hgmp_model::params::StartPlacement::Random;
    p.hunter_sensing_radius = 20.0;
    p.seed = seed;
    p
}

/// Parameters, grid and discs from which agents are built.
pub struct Kit {
    pub params: Params,
    pub grid: Arc<Grid>,
    pub discs: Arc<Discs>,
}

impl Kit {
    /// An open grid of the parameters' size.
    pub fn new(params: Params) -> Self {
        let grid = Grid::open(params.grid_width, params.grid_height, params.connectivity);
        Self::with_grid(params, grid)
    }

    pub fn with_grid(params: Params, grid: Grid) -> Self {
        let discs = Arc::new(Discs::new(&params));
        Kit {
            params,
            grid: Arc::new(grid),
            discs,
        }
    }

    pub fn tile(&self, x: u32, y: u32) -> Tile {
        self.grid.tile(x, y)
    }

    pub fn hunter(&self, id: u32) -> Hunter {
        Hunter::new(id, &self.params, self.grid.clone(), self.discs.clone())
    }

    pub fn gatherer(&self, id: u32) -> Gatherer {
        Gatherer::new(id, &self.params, self.grid.clone())
    }

    /// A gatherer standing on `tile` at `tick`, with nothing moved yet.
    pub fn gatherer_at(&self, id: u32, tick: u32, tile: Tile) -> Gatherer {
        let mut g = self.gatherer(id);
        g.handle_observation(&obs(tick, tile, 0.0));
        g
    }

    /// A hunter on `tile` that took `task` (on `task_tile`) at `tick`, having moved `cost`
    /// since the start: its hunting cost is `cost`.
    pub fn holding_hunter(
        &self,
        id: u32,
        tick: u32,
        tile: Tile,
        cost: f64,
        task: u32,
        task_tile: Tile,
    ) -> Hunter {
        let mut h = self.hunter(id);
        let o = offered(obs(tick, tile, cost), task, task_tile);
        h.handle_observation(&o)
            .expect("a free hunter takes an offer");
        h
    }
}

/// An observation with nothing offered or gathered.
pub fn obs(tick: u32, tile: Tile, odometer: f64) -> Observation {
    Observation::plain(tick, tile, odometer)
}

/// `o` with a task offered by the sensor.
pub fn offered(mut o: Observation, task: u32, tile: Tile) -> Observation {
    o.offered = Some(Sighting { task, tile });
    o
}

/// One request of phase 4 and its answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Exchange {
    pub gatherer: u32,
    pub request: HunterRequest,
    pub response: GathererResponse,
}

/// What happened in phases 2-4 of one tick between one hunter and some gatherers.
#[derive(Clone, Debug, PartialEq)]
pub struct Round {
    pub announcement: Option<Announcement>,
    pub readiness: Vec<Readiness>,
    pub exchanges: Vec<Exchange>,
    pub report: Option<NegotiationReport>,
}

impl Round {
    /// The shares of the gatherer in the offers sent, in sending order.
    pub fn offers(&self) -> Vec<f64> {
        self.exchanges
            .iter()
            .filter_map(|e| match e.request {
                HunterRequest::Offer { share_gatherer, .. } => Some(share_gatherer),
                _ => None,
            })
            .collect()
    }
}

fn by_id(gatherers: &mut [Gatherer], id: u32) -> &mut Gatherer {
    gatherers
        .iter_mut()
        .find(|g| g.id() == id)
        .expect("a gatherer with this id")
}

/// Phase 4 for one hunter, as `hgmp_engine::host::negotiate` runs it, with honest parties:
/// every message must be accepted. Returns the report and the exchanges in order.
pub fn negotiate(
    hunter: &mut Hunter,
    gatherers: &mut [Gatherer],
    readiness: &[Readiness],
) -> (Option<NegotiationReport>, Vec<Exchange>) {
    let mut sorted = readiness.to_vec();
    sorted.sort_by_key(|r| r.gatherer);
    for r in &sorted {
        hunter.handle_readiness(r).expect("readiness accepted");
    }
    let mut exchanges = Vec::new();
    if hunter.begin_negotiation() {
        while let Some((g, request)) = hunter.poll_request() {
            let response = by_id(gatherers, g)
                .handle_request(hunter.id(), request)
                .expect("request accepted");
            hunter
                .handle_response(g, response)
                .expect("response accepted");
            exchanges.push(Exchange {
                gatherer: g,
                request,
                response,
            });
        }
    }
    for g in gatherers.iter_mut() {
        g.end_negotiation();
    }
    (hunter.take_report(), exchanges)
}

/// Phases 2-4 of `tick` for one hunter and the gatherers (which must have observed `tick`):
/// the hunter announces, every gatherer runs ChoosePartner over that board, and the hunter
/// negotiates with those that chose it.
pub fn round(hunter: &mut Hunter, gatherers: &mut [Gatherer], tick: u32) -> Round {
    let out = hunter.poll_announce(tick);
    let board: Vec<Announcement> = out.announcement.into_iter().collect();
    let mut readiness = Vec::new();
    for g in gatherers.iter_mut() {
        g.handle_board(&board);
        readiness.extend(g.poll_readiness());
    }
    let (report, exchanges) = negotiate(hunter, gatherers, &readiness);
    Round {
        announcement: out.announcement,
        readiness,
        exchanges,
        report,
    }
}

/// The phases of a tick (SPEC section 7), for checks after each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Observe,
    Announce,
    Ready,
    Negotiate,
    Move,
}

/// Every agent of a hunter-gatherer mission, driven as the in-process engine does.
pub struct Team {
    pub hunters: Vec<Hunter>,
    pub gatherers: Vec<Gatherer>,
    /// Messages an agent refused (none in an honest mission).
    pub refused: u32,
}

impl Team {
    pub fn new(world: &World) -> Self {
        let p = world.params();
        let hunters = (0..p.hunters)
            .map(|i| Hunter::new(i, p, world.grid().clone(), world.discs().clone()))
            .collect();
        let gatherers = (0..p.gatherers)
            .map(|i| Gatherer::new(i, p, world.grid().clone()))
            .collect();
        Team {
            hunters,
            gatherers,
            refused: 0,
        }
    }

    /// One tick of the five phases; `check` sees the world after each phase.
    pub fn tick(&mut self, world: &mut World, mut check: impl FnMut(&World, Phase)) {
        let tick = world.tick();
        for (id, o) in world.observe() {
            match id.role {
                Role::Hunter => {
                    if self.hunters[id.index as usize]
                        .handle_observation(&o)
                        .is_err()
                    {
                        self.refused += 1;
                    }
                }
                _ => self.gatherers[id.index as usize].handle_observation(&o),
            }
        }
        check(world, Phase::Observe);

        let mut shares = Vec::new();
        let (mut announcements, mut drops) = (Vec::new(), Vec::new());
        for h in &mut self.hunters {
            let out = h.poll_announce(tick);
            shares.push(out.share);
            announcements.extend(out.announcement);
            drops.extend(out.drop);
        }
        shares.extend(self.gatherers.iter().map(|g| g.poll_share()));
        for a in &announcements {
            let _ = world.handle_announcement(a);
        }
        for d in &drops {
            let _ = world.handle_drop(d);
        }
        check(world, Phase::Announce);

        for h in &mut self.hunters {
            for s in &shares {
                h.handle_share(s, tick);
            }
        }
        let mut inbox: Vec<Vec<Readiness>> = vec![Vec::new(); self.hunters.len()];
        for g in &mut self.gatherers {
            g.handle_board(world.board());
            if let Some(r) = g.poll_readiness() {
                inbox[r.hunter as usize].push(r);
            }
        }
        check(world, Phase::Ready);

        for (h, mine) in self.hunters.iter_mut().zip(&inbox) {
            if mine.is_empty() {
                continue;
            }
            let (report, _) = negotiate(h, &mut self.gatherers, mine);
            if let Some(r) = report {
                let _ = world.handle_report(&r);
            }
        }
        for g in &mut self.gatherers {
            g.end_negotiation();
        }
        check(world, Phase::Negotiate);

        let mut steps: Vec<(AgentId, Step)> = Vec::new();
        for h in &mut self.hunters {
            steps.push((AgentId::hunter(h.id()), h.poll_step(tick)));
        }
        for g in &mut self.gatherers {
            steps.push((AgentId::gatherer(g.id()), g.poll_step()));
        }
        for (id, s) in &steps {
            let _ = world.handle_step(*id, s);
        }
        world.end_tick();
        check(world, Phase::Move);
    }
}
