//! The search every explorer runs every tick: the nearest frontier of its known map (a known
//! free tile with an unknown tile among its four orthogonal cells, `KnownMap::is_frontier`),
//! entering known tiles only. The answer is exactly [`Searcher::nearest`]'s with those two
//! tests as closures; under 4-connectivity it is a breadth-first search written for this case:
//! the neighbours of a tile and their coordinates come from the expanded tile's, so the search
//! divides once per expanded tile and asks the known map about each tile without a closure.

use super::{Found, Searcher};
use crate::ground::grid::Connectivity;
use crate::ground::grid::{Grid, Tile};
use crate::maps::known_map::{KnownAt, KnownMap};

impl Searcher {
    /// The nearest frontier of `known` at `tick` other than `start` for which `also` holds, by
    /// path distance through known tiles (ties: lowest tile index), and the first step toward
    /// it: what `nearest(grid, start, is_known, |t| is_frontier(t) && also(t))` finds.
    pub fn nearest_frontier(
        &mut self,
        grid: &Grid,
        known: &KnownMap,
        tick: u32,
        start: Tile,
        also: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        match grid.connectivity() {
            Connectivity::Eight => self.nearest(
                grid,
                start,
                |t| known.is_known(t, tick),
                |t| known.is_frontier(grid, t, tick) && also(t),
            ),
            Connectivity::Four => {
                self.begin(grid.len());
                // On an open grid (the paper's) every tile is free: no need to ask.
                if grid.all_free() {
                    self.frontier_bfs::<true>(grid, known.at(tick), start, also)
                } else {
                    self.frontier_bfs::<false>(grid, known.at(tick), start, also)
                }
            }
        }
    }

    /// `nearest_bfs` with the neighbours of `Grid::neighbors` (up, left, right, down: ascending)
    /// enumerated in place, layer by layer: each tile reached is queued with its first step,
    /// and the layers are runs of the queue, so neither distances nor first steps are stored
    /// per tile.
    fn frontier_bfs<const OPEN: bool>(
        &mut self,
        grid: &Grid,
        known: KnownAt<'_>,
        start: Tile,
        also: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        self.mark(start);
        self.trail.clear();
        // The goal found so far: the lowest frontier of the layer after `depth`.
        let mut best: Option<(Tile, Tile)> = None;
        // Layer 0, the start (which may be unknown): its neighbours are their own first steps.
        self.frontier_expand::<OPEN, false>(grid, known, start, |n| n, &mut best, &also);
        // `trail[..layer_end]` holds the tiles from 1 up to `depth` steps away.
        let (mut head, mut layer_end, mut depth) = (0, 0, 0.0);
        while let Some(&(u, fu)) = self.trail.get(head) {
            if head == layer_end {
                // Goals at distance d are all found while layer d - 1 is expanded.
                if best.is_some() {
                    break;
                }
                depth += 1.0;
                layer_end = self.trail.len();
            }
            head += 1;
            self.frontier_expand::<OPEN, true>(grid, known, u, |_| fu, &mut best, &also);
        }
        best.map(|(goal, first_step)| Found {
            goal,
            first_step,
            distance: depth + 1.0,
        })
    }

    /// Visit the four neighbours of `u`, in ascending order. `KNOWN_U`: `u` is known (every
    /// tile but the start, which is entered unasked), so a neighbour's side toward `u` is no
    /// unknown tile and goes untested.
    #[inline(always)]
    fn frontier_expand<const OPEN: bool, const KNOWN_U: bool>(
        &mut self,
        grid: &Grid,
        known: KnownAt<'_>,
        u: Tile,
        first: impl Fn(Tile) -> Tile,
        best: &mut Option<(Tile, Tile)>,
        also: &impl Fn(Tile) -> bool,
    ) {
        let w = grid.width();
        let (x, y) = (u % w, u / w);
        let skip = |side: Side| if KNOWN_U { side } else { Side::None };
        if y > 0 {
            let s = skip(Side::Down);
            self.frontier_visit::<OPEN>(grid, known, u - w, x, y - 1, s, &first, best, also);
        }
        if x > 0 {
            let s = skip(Side::Right);
            self.frontier_visit::<OPEN>(grid, known, u - 1, x - 1, y, s, &first, best, also);
        }
        if x + 1 < w {
            let s = skip(Side::Left);
            self.frontier_visit::<OPEN>(grid, known, u + 1, x + 1, y, s, &first, best, also);
        }
        if y + 1 < grid.height() {
            let s = skip(Side::Up);
            self.frontier_visit::<OPEN>(grid, known, u + w, x, y + 1, s, &first, best, also);
        }
    }

    /// One neighbour `n` at (`x`, `y`) of the tile being expanded: reach and queue it if it is
    /// free, known and new, and keep it as the goal if it is the lowest frontier so far.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn frontier_visit<const OPEN: bool>(
        &mut self,
        grid: &Grid,
        known: KnownAt<'_>,
        n: Tile,
        x: u32,
        y: u32,
        known_side: Side,
        first: &impl Fn(Tile) -> Tile,
        best: &mut Option<(Tile, Tile)>,
        also: &impl Fn(Tile) -> bool,
    ) {
        if (!OPEN && !grid.is_free(n)) || self.is_reached(n) || !known.is_known(n) {
            return;
        }
        self.mark(n);
        let first = first(n);
        match *best {
            // Only a lower frontier would do; the search ends with this layer, so nothing more
            // is queued.
            Some((g, _)) => {
                if n < g && is_frontier(grid, known, n, x, y, known_side) && also(n) {
                    *best = Some((n, first));
                }
            }
            None => {
                if is_frontier(grid, known, n, x, y, known_side) && also(n) {
                    *best = Some((n, first));
                }
                self.trail.push((n, first));
            }
        }
    }
}

/// A side of a tile whose neighbour is known to be known (the tile the search came from).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Side {
    None,
    Left,
    Right,
    Up,
    Down,
}

/// A known free tile `n` at (`x`, `y`) with an unknown orthogonal neighbour (the one on
/// `known_side` is known).
#[inline(always)]
fn is_frontier(grid: &Grid, known: KnownAt<'_>, n: Tile, x: u32, y: u32, known_side: Side) -> bool {
    let (w, h) = (grid.width(), grid.height());
    (known_side != Side::Left && x > 0 && !known.is_known(n - 1))
        || (known_side != Side::Right && x + 1 < w && !known.is_known(n + 1))
        || (known_side != Side::Up && y > 0 && !known.is_known(n - w))
        || (known_side != Side::Down && y + 1 < h && !known.is_known(n + w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The same goal, first step, distance and work as the general search, on random grids
        /// (both connectivities, obstacles), known maps with forgetting, and goal filters.
        #[test]
        fn nearest_frontier_is_the_general_search(
            grid in super::super::tests::arb_grid_up_to(12),
            stamps in proptest::collection::vec(0u32..12, 1..200),
            unknown_bits in any::<u64>(),
            also_bits in any::<u64>(),
            tick in 0u32..14,
        ) {
            let mut known = KnownMap::new(grid.len(), Some(6));
            for t in 0..grid.len() as Tile {
                if (unknown_bits >> (t % 64)) & 7 != 0 {
                    known.see(t, stamps[t as usize % stamps.len()]);
                }
            }
            let also = |t: Tile| (also_bits >> (t % 64)) & 3 != 0;
            let (mut a, mut b) = (Searcher::new(grid.len()), Searcher::new(0));
            for start in 0..grid.len() as Tile {
                for filter in [false, true] {
                    let want = a.nearest(
                        &grid,
                        start,
                        |t| known.is_known(t, tick),
                        |t| known.is_frontier(&grid, t, tick) && (!filter || also(t)),
                    );
                    let got = b.nearest_frontier(&grid, &known, tick, start, |t| !filter || also(t));
                    prop_assert_eq!(got, want, "start {}", start);
                    prop_assert_eq!(a.reached(), b.reached());
                }
            }
        }
    }
}
