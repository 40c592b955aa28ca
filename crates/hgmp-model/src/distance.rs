//! Shortest-path distances between tiles as agents use them: closed-form on an open grid,
//! otherwise from cached distance fields (one per target tile), and the next step along a
//! shortest path.

use crate::grid::{Grid, Tile};

/// Distance oracle with a cache of distance fields keyed by target tile.
#[derive(Clone, Debug)]
pub struct Distances {
    _todo: (),
}

impl Distances {
    pub fn new(grid: &Grid) -> Self {
        let _ = grid;
        todo!("helper")
    }

    /// Shortest path length from `a` to `b`; `f64::INFINITY` if unreachable.
    pub fn between(&mut self, grid: &Grid, a: Tile, b: Tile) -> f64 {
        let _ = (grid, a, b);
        todo!("helper")
    }

    /// The next tile on a shortest path from `from` to `to`: the neighbour `n` minimising
    /// `step_cost(from, n) + between(n, to)`, ties (within 1e-9) to the lowest index. `None` when
    /// `from == to` or `to` is unreachable.
    pub fn step_toward(&mut self, grid: &Grid, from: Tile, to: Tile) -> Option<Tile> {
        let _ = (grid, from, to);
        todo!("helper")
    }

    /// Drop cached fields whose target tile fails `keep`.
    pub fn retain(&mut self, keep: impl Fn(Tile) -> bool) {
        let _ = keep;
        todo!("helper")
    }
}
