//! The nearest frontier for many explorers at once: one multi-source search from every frontier
//! tile of a known map gives, for every passable tile, its distance to the nearest frontier and
//! the lowest-index frontier at that distance. An explorer standing anywhere then finds the
//! frontier and the first step that [`Searcher::nearest`] would find, by looking at its
//! neighbours only, however far the frontier is.
//!
//! Why the answers agree (4- and 8-connectivity, distances within [`EPSILON`] equal): let `f` be
//! the field and `D = min cost(s, n) + f(n)` over the passable neighbours `n` of the start `s`
//! (when `s` is not itself a frontier, `D` is the distance from `s` to its nearest frontier).
//! The frontiers at distance `D` from `s` are exactly the nearest frontiers of the neighbours
//! with `cost + f(n) = D`, so the lowest of them is the lowest of those neighbours' labels; call
//! it `G`. A neighbour begins a shortest path to `G` iff `cost + f(n) = D` and `G` is among its
//! nearest frontiers, i.e. its label is `G` (it cannot be lower: that frontier would be at `D`
//! from `s` too). The lowest such neighbour is the search's first step.

use std::collections::{BinaryHeap, VecDeque};

use crate::grid::{Grid, Tile};
use crate::known_map::KnownMap;
use crate::params::Connectivity;
use crate::search::{EPSILON, Found, Open};

/// Distances to the nearest frontier and its index, for one known map at one tick.
#[derive(Clone, Debug, Default)]
pub struct FrontierField {
    /// Distance to the nearest frontier through passable tiles; INFINITY where none.
    dist: Vec<f64>,
    /// The lowest-index frontier at `dist` (valid where `dist` is finite).
    label: Vec<Tile>,
    settled: Vec<bool>,
    /// Known (and so passable) at the field's tick.
    known: Vec<bool>,
    queue: VecDeque<Tile>,
    heap: BinaryHeap<Open>,
}

impl FrontierField {
    /// The field of `known` at `tick`: passable tiles are the known free ones, frontiers as
    /// [`KnownMap::is_frontier`] says.
    pub fn compute(&mut self, grid: &Grid, known: &KnownMap, tick: u32) {
        let n = grid.len();
        self.dist.clear();
        self.dist.resize(n, f64::INFINITY);
        self.label.resize(n, 0);
        self.queue.clear();
        self.heap.clear();
        self.known.clear();
        self.known
            .extend((0..n as Tile).map(|t| known.is_known(t, tick)));
        // The frontiers, as `KnownMap::is_frontier` says, from the known tiles at hand.
        let (w, h) = (grid.width() as usize, grid.height() as usize);
        let kn = &self.known;
        for y in 0..h {
            for x in 0..w {
                let t = y * w + x;
                if kn[t]
                    && grid.is_free(t as Tile)
                    && ((x > 0 && !kn[t - 1])
                        || (x + 1 < w && !kn[t + 1])
                        || (y > 0 && !kn[t - w])
                        || (y + 1 < h && !kn[t + w]))
                {
                    self.dist[t] = 0.0;
                    self.label[t] = t as Tile;
                    self.queue.push_back(t as Tile);
                }
            }
        }
        let kn = &self.known;
        let passable = |t: Tile| kn[t as usize];
        match grid.connectivity() {
            Connectivity::Four => {
                // Layer by layer: every tile of layer d is expanded before any of layer d + 1,
                // so a tile's label is final (the lowest of its parents') when it is expanded.
                while let Some(u) = self.queue.pop_front() {
                    let (du, lu) = (self.dist[u as usize], self.label[u as usize]);
                    let dn = du + 1.0;
                    for (v, _) in grid.neighbors(u) {
                        let vi = v as usize;
                        if self.dist[vi] == f64::INFINITY {
                            if passable(v) {
                                self.dist[vi] = dn;
                                self.label[vi] = lu;
                                self.queue.push_back(v);
                            }
                        } else if self.dist[vi] == dn && lu < self.label[vi] {
                            self.label[vi] = lu;
                        }
                    }
                }
            }
            Connectivity::Eight => {
                // Dijkstra with the relaxation rule of `Searcher::nearest`: a label becomes the
                // lowest among all parents within EPSILON of the tile's distance; every step
                // costs at least 1, so those parents are settled before the tile.
                self.settled.clear();
                self.settled.resize(n, false);
                for t in self.queue.drain(..) {
                    self.heap.push(Open { dist: 0.0, tile: t });
                }
                while let Some(Open { tile: u, .. }) = self.heap.pop() {
                    let ui = u as usize;
                    if self.settled[ui] {
                        continue;
                    }
                    self.settled[ui] = true;
                    let (du, lu) = (self.dist[ui], self.label[ui]);
                    for (v, cost) in grid.neighbors(u) {
                        let vi = v as usize;
                        if self.settled[vi] || !passable(v) {
                            continue;
                        }
                        let dn = du + cost;
                        if self.dist[vi] == f64::INFINITY || dn < self.dist[vi] - EPSILON {
                            self.dist[vi] = dn;
                            self.label[vi] = lu;
                            self.heap.push(Open { dist: dn, tile: v });
                        } else if dn <= self.dist[vi] + EPSILON && lu < self.label[vi] {
                            self.label[vi] = lu;
                        }
                    }
                }
            }
        }
    }

    /// What `Searcher::nearest` from `start`, entering known tiles, with the frontiers as goals,
    /// finds on the map this field was computed from. `None` when the field cannot tell: the
    /// start is itself a frontier (the search looks for another one).
    pub fn nearest(&self, grid: &Grid, start: Tile) -> Option<Option<Found>> {
        if self.dist[start as usize] == 0.0 {
            return None;
        }
        let neighbours = grid.neighbors(start);
        // Only known tiles have a finite distance.
        let via = |&(n, cost): &(Tile, f64)| {
            let d = self.dist[n as usize];
            d.is_finite().then_some((n, cost + d))
        };
        let Some(best) = neighbours
            .as_slice()
            .iter()
            .filter_map(via)
            .map(|(_, d)| d)
            .reduce(f64::min)
        else {
            return Some(None);
        };
        let on_best = |&(_, d): &(Tile, f64)| d <= best + EPSILON;
        let goal = neighbours
            .as_slice()
            .iter()
            .filter_map(via)
            .filter(on_best)
            .map(|(n, _)| self.label[n as usize])
            .min()
            .expect("a neighbour is on the best path");
        let first_step = neighbours
            .as_slice()
            .iter()
            .filter_map(via)
            .filter(on_best)
            .map(|(n, _)| n)
            .find(|&n| self.label[n as usize] == goal)
            .expect("the goal's label came from a neighbour");
        Some(Some(Found {
            goal,
            first_step,
            distance: best,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::Searcher;
    use proptest::prelude::*;

    /// Grids up to 16x16, both connectivities, up to half the tiles blocked.
    fn arb_grid() -> impl Strategy<Value = Grid> {
        crate::search::tests::arb_grid_up_to(16)
    }

    proptest! {
        /// The field answers exactly as the breadth-first / Dijkstra search it replaces, on random
        /// grids (both connectivities, obstacles) and random known maps with forgetting.
        #[test]
        fn field_matches_the_search(
            grid in arb_grid(),
            stamps in proptest::collection::vec(0u32..12, 1..400),
            unknown_bits in any::<u64>(),
            tick in 0u32..14,
        ) {
            let mut known = KnownMap::new(grid.len(), Some(6));
            for t in 0..grid.len() as Tile {
                // A mostly known map, with holes, some of them forgotten stamps.
                if (unknown_bits >> (t % 64)) & 7 != 0 {
                    known.see(t, stamps[t as usize % stamps.len()]);
                }
            }
            let mut field = FrontierField::default();
            field.compute(&grid, &known, tick);
            let mut s = Searcher::new(grid.len());
            for start in 0..grid.len() as Tile {
                let want = s.nearest(
                    &grid,
                    start,
                    |t| known.is_known(t, tick),
                    |t| known.is_frontier(&grid, t, tick),
                );
                match field.nearest(&grid, start) {
                    None => prop_assert!(known.is_frontier(&grid, start, tick)),
                    Some(got) => {
                        prop_assert_eq!(got.map(|f| (f.goal, f.first_step)), want.map(|f| (f.goal, f.first_step)), "start {}", start);
                        if let (Some(g), Some(w)) = (got, want) {
                            prop_assert!((g.distance - w.distance).abs() < 1e-9);
                        }
                    }
                }
            }
        }
    }
}
