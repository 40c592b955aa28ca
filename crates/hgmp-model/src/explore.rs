//! Frontier exploration (Yamauchi 1997) as hunters and generalists do it: the team's known map,
//! the nearest frontier by path distance, and the steps toward it. The known map is updated from
//! the agent's own sensing and from the shares of the others.

use crate::grid::{Grid, Tile};
use crate::known_map::{Disc, KnownMap};
use crate::messages::{AgentId, MapShare, Role};
use crate::params::{Frontier, Params};
use crate::search::Searcher;
use std::sync::Arc;

/// The sensing discs of the three roles (every agent can mark any sender's disc).
#[derive(Clone, Debug)]
pub struct Discs {
    pub hunter: Disc,
    pub gatherer: Disc,
    pub generalist: Disc,
}

impl Discs {
    pub fn new(params: &Params) -> Self {
        Discs {
            hunter: Disc::new(params.hunter_sensing_radius),
            gatherer: Disc::new(params.gatherer_sensing_radius),
            // Generalists explore like hunters and see as far.
            generalist: Disc::new(params.hunter_sensing_radius),
        }
    }

    pub fn of(&self, role: Role) -> &Disc {
        match role {
            Role::Hunter => &self.hunter,
            Role::Gatherer => &self.gatherer,
            Role::Generalist => &self.generalist,
        }
    }
}

/// An exploring agent's map and frontier choice.
#[derive(Clone, Debug)]
pub struct Explorer {
    me: AgentId,
    grid: Arc<Grid>,
    discs: Arc<Discs>,
    known: KnownMap,
    searcher: Searcher,
    frontier: Frontier,
    radius: f64,
    /// The frontier this agent headed for in its last move.
    target: Option<Tile>,
    /// Targets that lower-id agents of the same role shared this tick.
    peer_targets: Vec<Tile>,
}

impl Explorer {
    pub fn new(me: AgentId, grid: Arc<Grid>, discs: Arc<Discs>, params: &Params) -> Self {
        let forget = params.perpetual.then_some(params.forget_after);
        Explorer {
            me,
            known: KnownMap::new(grid.len(), forget),
            searcher: Searcher::new(grid.len()),
            grid,
            discs,
            frontier: params.hunter_frontier,
            radius: params.hunter_sensing_radius,
            target: None,
            peer_targets: Vec::new(),
        }
    }

    pub fn known(&self) -> &KnownMap {
        &self.known
    }

    pub fn target(&self) -> Option<Tile> {
        self.target
    }

    /// Forget the current target (the agent stopped exploring).
    pub fn clear_target(&mut self) {
        self.target = None;
    }

    /// Phase 1: mark what this agent senses from `tile`; forget last tick's peer targets.
    pub fn sense(&mut self, tile: Tile, tick: u32) {
        let disc = self.discs.of(self.me.role);
        self.known.see_disc(&self.grid, disc, tile, tick);
        self.peer_targets.clear();
    }

    /// Phase 2-3: another agent's share (the caller hands them over in sender order).
    pub fn handle_share(&mut self, share: &MapShare, tick: u32) {
        if share.from == self.me || !self.grid.contains(share.tile) {
            return;
        }
        let disc = self.discs.of(share.from.role);
        self.known.see_disc(&self.grid, disc, share.tile, tick);
        if share.from.role == self.me.role
            && share.from.index < self.me.index
            && let Some(t) = share.target.filter(|&t| self.grid.contains(t))
        {
            self.peer_targets.push(t);
        }
    }

    /// Phase 5: up to `speed` steps toward the nearest frontier from `tile`. Empty when no
    /// frontier can be reached (the map is fully known for now): the agent waits.
    pub fn steps(&mut self, tile: Tile, tick: u32, speed: u32) -> Vec<Tile> {
        let mut out = Vec::with_capacity(speed as usize);
        let mut cur = tile;
        self.target = None;
        for _ in 0..speed {
            let Some(found) = self.nearest_frontier(cur, tick) else {
                break;
            };
            if self.target.is_none() {
                self.target = Some(found.goal);
            }
            out.push(found.first_step);
            cur = found.first_step;
        }
        out
    }

    fn nearest_frontier(&mut self, from: Tile, tick: u32) -> Option<crate::search::Found> {
        let (grid, known) = (&*self.grid, &self.known);
        let passable = |t: Tile| known.is_known(t, tick);
        if self.frontier == Frontier::Coordinated && !self.peer_targets.is_empty() {
            let peers = &self.peer_targets;
            let radius = self.radius;
            let free_of_peers = |t: Tile| {
                known.is_frontier(grid, t, tick)
                    && peers.iter().all(|&p| grid.euclid(p, t) >= radius)
            };
            if let Some(f) = self.searcher.nearest(grid, from, passable, free_of_peers) {
                return Some(f);
            }
        }
        self.searcher
            .nearest(grid, from, passable, |t| known.is_frontier(grid, t, tick))
    }
}
