//! Exact shortest-path searches on the grid: nearest goal (frontier search) with the first step
//! toward it, full distance fields, and connected regions. Breadth-first under 4-connectivity,
//! Dijkstra under 8-connectivity. Scratch buffers are reused so a search allocates nothing.

use crate::grid::{Grid, Tile};

/// The goal a search found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Found {
    pub goal: Tile,
    /// The lowest-index neighbour of the start that begins a shortest path to `goal`.
    pub first_step: Tile,
    pub distance: f64,
}

/// Reusable scratch space for searches on grids of one size.
#[derive(Clone, Debug)]
pub struct Searcher {
    _todo: (),
}

impl Searcher {
    pub fn new(tiles: usize) -> Self {
        let _ = tiles;
        todo!("helper")
    }

    /// The nearest tile other than `start`, by path distance through `passable` tiles (ties:
    /// lowest tile index), for which `is_goal` holds; `None` if none can be reached.
    pub fn nearest(
        &mut self,
        grid: &Grid,
        start: Tile,
        passable: impl Fn(Tile) -> bool,
        is_goal: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        let _ = (grid, start, passable, is_goal);
        todo!("helper")
    }

    /// Distance from `source` to every tile over free tiles; `f64::INFINITY` where unreachable.
    pub fn distance_field(&mut self, grid: &Grid, source: Tile) -> Vec<f64> {
        let _ = (grid, source);
        todo!("helper")
    }
}

/// The grid with every free tile outside its largest connected free region blocked (ties: the
/// region holding the lowest tile index), so that every free tile can reach every other.
pub fn largest_region(grid: &Grid) -> Grid {
    let _ = grid;
    todo!("helper")
}
