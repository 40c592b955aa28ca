//! The generalist of the single-type baseline (SPEC section 10): it explores like a hunter and,
//! when the sensor gives it a hidden task, claims it and walks to it itself; no board, no
//! negotiation.
//!
//! Call order within a tick: `handle_observation` (phase 1); `poll_share` (phase 2);
//! `handle_share` for the others' shares (phase 3); `poll_step` (phase 5).

use crate::agents::explore::Explorer;
use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::AgentId;
use crate::ground::messages::{MapShare, Observation, Sighting, Step};
use crate::ground::params::Params;
use crate::maps::distance::Distances;
use crate::maps::known_map::Discs;
use crate::maps::sharing::Sharing;
use std::sync::Arc;

/// One generalist's state machine.
#[derive(Clone, Debug)]
pub struct Generalist {
    id: u32,
    speed: u32,
    grid: Arc<Grid>,
    explorer: Explorer,
    distances: Distances,
    tile: Tile,
    claim: Option<Sighting>,
}

impl Generalist {
    /// A generalist that shares nothing with others (for tests and tools; hosts use
    /// [`Generalist::hosted`]).
    pub fn new(id: u32, params: &Params, grid: Arc<Grid>, discs: Arc<Discs>) -> Self {
        Generalist::hosted(id, params, grid, discs, &Sharing::new())
    }

    /// A generalist whose explorer shares what its host shares (`sharing`).
    pub fn hosted(
        id: u32,
        params: &Params,
        grid: Arc<Grid>,
        discs: Arc<Discs>,
        sharing: &Sharing,
    ) -> Self {
        Generalist {
            id,
            speed: params.speed_generalist,
            explorer: Explorer::hosted(
                AgentId::generalist(id),
                grid.clone(),
                discs,
                params,
                sharing,
            ),
            distances: Distances::new(&grid),
            grid,
            tile: 0,
            claim: None,
        }
    }

    pub fn id(&self) -> u32 {
        self.id
    }

    pub fn tile(&self) -> Tile {
        self.tile
    }

    /// The task it is walking to.
    pub fn claim(&self) -> Option<Sighting> {
        self.claim
    }

    pub fn explorer(&self) -> &Explorer {
        &self.explorer
    }

    /// Phase 1.
    pub fn handle_observation(&mut self, obs: &Observation) {
        self.tile = obs.tile;
        self.explorer.sense(obs.tile, obs.tick);
        if self.claim.is_some_and(|c| obs.gathered.contains(&c.task)) {
            self.claim = None;
            self.distances.retain(|_| false);
        }
        if self.claim.is_none()
            && let Some(s) = obs.offered
        {
            self.claim = Some(s);
            self.explorer.clear_target();
        }
    }

    /// Phase 2.
    pub fn poll_share(&self) -> MapShare {
        let target = if self.claim.is_some() {
            None
        } else {
            self.explorer.target()
        };
        MapShare {
            from: AgentId::generalist(self.id),
            tile: self.tile,
            target,
        }
    }

    /// Phase 3.
    pub fn handle_share(&mut self, share: &MapShare, tick: u32) {
        self.explorer.handle_share(share, tick);
    }

    /// Phase 3: the shares of a tick, in sender order.
    pub fn handle_shares(&mut self, shares: &[MapShare], tick: u32) {
        self.explorer.handle_shares(shares, tick);
    }

    /// Phase 5: toward the claimed task, or toward the nearest frontier.
    #[must_use]
    pub fn poll_step(&mut self, tick: u32) -> Step {
        let mut step = Step::default();
        self.poll_step_into(tick, &mut step);
        step
    }

    /// [`Generalist::poll_step`] into `step` (overwritten; its buffer reused).
    pub fn poll_step_into(&mut self, tick: u32, step: &mut Step) {
        step.claim = None;
        step.tally = None;
        let Some(c) = self.claim else {
            self.explorer
                .steps_into(self.tile, tick, self.speed, &mut step.tiles);
            return;
        };
        let tiles = &mut step.tiles;
        tiles.clear();
        let mut cur = self.tile;
        for _ in 0..self.speed {
            let Some(next) = self.distances.step_toward(&self.grid, cur, c.tile) else {
                break;
            };
            tiles.push(next);
            cur = next;
        }
    }
}
