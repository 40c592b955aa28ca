//! Shortest-path distances between tiles as agents use them: closed-form on an open grid,
//! otherwise from cached distance fields (one per target tile), and the next step along a
//! shortest path. The searches themselves live in `search/`.

use std::collections::BTreeMap;

use crate::ground::grid::{Grid, Tile};
use crate::maps::search::{EPSILON, Searcher};

/// Distance oracle with a cache of distance fields keyed by target tile.
///
/// Built for one grid: pass that same grid to every call. On an open grid (`Grid::all_free`)
/// distances are closed-form and nothing is cached. Otherwise `between(a, b)` always reads the
/// field of its target `b`, never that of `a`, so a distance does not depend on what happens to
/// be cached (under 8-connectivity the two could differ in their last bits).
#[derive(Clone, Debug)]
pub struct Distances {
    open: bool,
    /// Fields by target; a `BTreeMap` so that any iteration over the cache is in tile order.
    fields: BTreeMap<Tile, Vec<f64>>,
    searcher: Searcher,
}

impl Distances {
    pub fn new(grid: &Grid) -> Self {
        let open = grid.all_free();
        Distances {
            open,
            fields: BTreeMap::new(),
            // No search ever runs on an open grid.
            searcher: Searcher::new(if open { 0 } else { grid.len() }),
        }
    }

    /// Shortest path length from `a` to `b`; `f64::INFINITY` if unreachable (or if either tile
    /// is blocked).
    pub fn between(&mut self, grid: &Grid, a: Tile, b: Tile) -> f64 {
        if self.open {
            grid.open_distance(a, b)
        } else {
            self.field(grid, b)[a as usize]
        }
    }

    /// The next tile on a shortest path from `from` to `to`: the neighbour `n` minimising
    /// `step_cost(from, n) + between(n, to)`, ties (within 1e-9) to the lowest index. `None` when
    /// `from == to` or `to` is unreachable.
    pub fn step_toward(&mut self, grid: &Grid, from: Tile, to: Tile) -> Option<Tile> {
        // Checked first: a blocked `from` has free neighbours that may reach `to`.
        if from == to || self.between(grid, from, to) == f64::INFINITY {
            return None;
        }
        let neighbors = grid.neighbors(from);
        let mut via = [f64::INFINITY; 8];
        for (k, &(n, cost)) in neighbors.as_slice().iter().enumerate() {
            via[k] = cost + self.between(grid, n, to);
        }
        let via = &via[..neighbors.as_slice().len()];
        let min = via.iter().copied().fold(f64::INFINITY, f64::min);
        if min == f64::INFINITY {
            return None;
        }
        neighbors
            .as_slice()
            .iter()
            .zip(via)
            .find(|&(_, &d)| d <= min + EPSILON)
            .map(|(&(n, _), _)| n)
    }

    /// Drop cached fields whose target tile fails `keep`.
    pub fn retain(&mut self, keep: impl Fn(Tile) -> bool) {
        self.fields.retain(|&t, _| keep(t));
    }

    /// Number of cached distance fields (always 0 on an open grid).
    pub fn cached(&self) -> usize {
        self.fields.len()
    }

    fn field(&mut self, grid: &Grid, target: Tile) -> &[f64] {
        let searcher = &mut self.searcher;
        self.fields
            .entry(target)
            .or_insert_with(|| searcher.distance_field(grid, target))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::grid::Connectivity;
    use crate::maps::search::tests::{arb_grid, reference_field};
    use proptest::prelude::*;

    fn close(a: f64, b: f64) -> bool {
        a == b || (a - b).abs() <= 1e-9
    }

    #[test]
    fn open_grid_is_closed_form_and_caches_nothing() {
        let g = Grid::open(10, 10, Connectivity::Eight);
        let mut d = Distances::new(&g);
        assert_eq!(d.between(&g, 0, 99), g.open_distance(0, 99));
        // From (0, 0) toward (9, 3), straight (tile 1) and diagonal (tile 11) first moves both
        // begin shortest paths; the lower index wins. Toward (3, 9) they are 10 and 11.
        assert_eq!(d.step_toward(&g, 0, g.tile(9, 3)), Some(1));
        assert_eq!(d.step_toward(&g, 0, g.tile(3, 9)), Some(10));
        // Toward (9, 9) only the diagonal is on a shortest path.
        assert_eq!(d.step_toward(&g, 0, 99), Some(11));
        assert_eq!(d.step_toward(&g, 5, 5), None);
        assert_eq!(d.cached(), 0);
    }

    #[test]
    fn fields_are_cached_per_target_and_retained_by_predicate() {
        let mut blocked = vec![false; 16];
        blocked[5] = true;
        let g = Grid::new(4, 4, blocked, Connectivity::Four);
        let mut d = Distances::new(&g);
        assert_eq!(d.between(&g, 0, 15), 6.0);
        assert_eq!(d.between(&g, 15, 0), 6.0);
        assert_eq!(d.between(&g, 0, 5), f64::INFINITY);
        assert_eq!(d.step_toward(&g, 0, 5), None);
        // A blocked tile reaches nothing, although its free neighbours reach the target.
        assert_eq!(d.step_toward(&g, 5, 0), None);
        assert_eq!(d.cached(), 3);
        d.retain(|t| t != 0);
        assert_eq!(d.cached(), 2);
        d.retain(|_| false);
        assert_eq!(d.cached(), 0);
        assert_eq!(d.between(&g, 0, 15), 6.0);
    }

    proptest! {
        #[test]
        fn between_matches_reference(grid in arb_grid(), a in any::<u32>(), b in any::<u32>()) {
            let (a, b) = (a % grid.len() as u32, b % grid.len() as u32);
            let mut d = Distances::new(&grid);
            let got = d.between(&grid, a, b);
            let expected = if grid.is_free(a) && grid.is_free(b) {
                reference_field(&grid, b, |_| true)[a as usize]
            } else {
                f64::INFINITY
            };
            prop_assert!(close(got, expected), "{got} vs {expected}");
            prop_assert!(close(got, d.between(&grid, b, a)));
        }

        #[test]
        fn step_toward_walks_a_shortest_path(grid in arb_grid(), a in any::<u32>(), b in any::<u32>()) {
            let (a, b) = (a % grid.len() as u32, b % grid.len() as u32);
            let mut d = Distances::new(&grid);
            let total = d.between(&grid, a, b);
            if !total.is_finite() || a == b {
                prop_assert_eq!(d.step_toward(&grid, a, b), None);
                return Ok(());
            }
            let (mut at, mut walked, mut steps) = (a, 0.0, 0);
            while let Some(next) = d.step_toward(&grid, at, b) {
                // The lowest neighbour that lies on a shortest path.
                let lowest = grid
                    .neighbors(at)
                    .into_iter()
                    .find(|&(n, c)| close(c + d.between(&grid, n, b), d.between(&grid, at, b)))
                    .map(|(n, _)| n);
                prop_assert_eq!(Some(next), lowest);
                let left = d.between(&grid, next, b);
                prop_assert!(left < d.between(&grid, at, b));
                walked += grid.step_cost(at, next).unwrap();
                steps += 1;
                at = next;
                prop_assert!(steps <= grid.len());
            }
            prop_assert_eq!(at, b);
            prop_assert!(close(walked, total));
            if grid.connectivity() == Connectivity::Four {
                prop_assert_eq!(steps as f64, total);
            }
        }
    }
}
