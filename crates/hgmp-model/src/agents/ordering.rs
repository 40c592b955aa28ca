//! The order in which a gatherer visits the tasks of its plan: exact (Held-Karp over the
//! distance matrix) or greedy (nearest next). The path is open: it starts at the gatherer's tile
//! and does not return. Distances come in as numbers; computing them is `distance.rs`'s job.

use crate::maps::search::EPSILON;

/// The most waypoints `optimal` accepts: its table has `2^n * n` entries.
pub const MAX_OPTIMAL_WAYPOINTS: usize = 16;

/// An order of waypoints and the legs of the open path through them.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Waypoint indices in visiting order.
    pub order: Vec<usize>,
    /// `legs[k]` is the length of the leg that ends at `order[k]`.
    pub legs: Vec<f64>,
    pub total: f64,
}

impl Route {
    /// The route through no waypoint.
    pub fn empty() -> Self {
        Route {
            order: Vec::new(),
            legs: Vec::new(),
            total: 0.0,
        }
    }

    /// The route visiting `order`, with its legs and total.
    #[cfg(test)]
    fn along(order: Vec<usize>, from_start: &[f64], between: &[f64]) -> Self {
        let mut route = Route {
            order,
            ..Route::empty()
        };
        route.measure(from_start, between);
        route
    }

    /// The legs and total of `self.order`.
    fn measure(&mut self, from_start: &[f64], between: &[f64]) {
        let n = from_start.len();
        self.legs.clear();
        let mut at: Option<usize> = None;
        for &i in &self.order {
            self.legs.push(match at {
                None => from_start[i],
                Some(a) => between[a * n + i],
            });
            at = Some(i);
        }
        self.total = self.legs.iter().sum();
    }
}

/// Scratch space of the orderings, so that a gatherer that orders its plan every tick allocates
/// nothing once warm. Holds no state between calls.
#[derive(Clone, Debug, Default)]
pub struct Orderer {
    rest: Vec<f64>,
    visited: Vec<bool>,
}

/// The shortest open path from the start through every waypoint. `from_start[i]` is the
/// distance from the start to waypoint `i`; `between` is the symmetric `n x n` distance matrix,
/// row-major. Ties (within 1e-9): the lexicographically smallest order. Infinite distances are
/// allowed; if every order is infinite, the order is `0, 1, ..., n - 1`.
///
/// # Panics
/// If `between` is not `n x n`, or `n` exceeds [`MAX_OPTIMAL_WAYPOINTS`].
pub fn optimal(from_start: &[f64], between: &[f64]) -> Route {
    let mut route = Route::empty();
    Orderer::default().optimal(from_start, between, &mut route);
    route
}

/// Nearest next waypoint first (ties within 1e-9: lowest index).
///
/// # Panics
/// If `between` is not `n x n`.
pub fn greedy(from_start: &[f64], between: &[f64]) -> Route {
    let mut route = Route::empty();
    Orderer::default().greedy(from_start, between, &mut route);
    route
}

impl Orderer {
    /// [`optimal`], into `route`.
    pub fn optimal(&mut self, from_start: &[f64], between: &[f64], route: &mut Route) {
        let n = from_start.len();
        assert_eq!(between.len(), n * n, "distance matrix size");
        assert!(
            n <= MAX_OPTIMAL_WAYPOINTS,
            "too many waypoints for the exact ordering"
        );
        route.order.clear();
        if n == 0 {
            route.legs.clear();
            route.total = 0.0;
            return;
        }
        // rest[s * n + i]: the shortest path that starts at waypoint i and visits every waypoint
        // of the set s (a bit mask holding i). A suffix table, so that the order can be rebuilt
        // from the front, taking the lowest waypoint that still allows the optimum at each
        // position.
        let full = (1usize << n) - 1;
        let rest = &mut self.rest;
        rest.clear();
        rest.resize((full + 1) * n, f64::INFINITY);
        for i in 0..n {
            rest[(1 << i) * n + i] = 0.0;
        }
        for s in 1..=full {
            if s.count_ones() < 2 {
                continue;
            }
            for i in bits(s) {
                let without = s & !(1 << i);
                let row = &between[i * n..(i + 1) * n];
                let mut best = f64::INFINITY;
                for j in bits(without) {
                    best = best.min(row[j] + rest[without * n + j]);
                }
                rest[s * n + i] = best;
            }
        }
        let optimum = (0..n)
            .map(|i| from_start[i] + rest[full * n + i])
            .fold(f64::INFINITY, f64::min);
        // A budget against the optimum, not a tolerance per step, so that ties cannot drift.
        let budget = optimum + EPSILON;
        let (mut left, mut spent, mut at) = (full, 0.0, None::<usize>);
        while left != 0 {
            let leg = |j: usize| match at {
                None => from_start[j],
                Some(a) => between[a * n + j],
            };
            let cost = |j: usize| spent + leg(j) + rest[left * n + j];
            // Rounding in the other order of summation could leave no waypoint within the
            // budget; the cheapest one is then the answer.
            let next = bits(left)
                .find(|&j| cost(j) <= budget)
                .unwrap_or_else(|| lowest_min(bits(left), cost));
            spent += leg(next);
            route.order.push(next);
            left &= !(1 << next);
            at = Some(next);
        }
        route.measure(from_start, between);
    }

    /// [`greedy`], into `route`.
    pub fn greedy(&mut self, from_start: &[f64], between: &[f64], route: &mut Route) {
        let n = from_start.len();
        assert_eq!(between.len(), n * n, "distance matrix size");
        let visited = &mut self.visited;
        visited.clear();
        visited.resize(n, false);
        route.order.clear();
        let mut at: Option<usize> = None;
        for _ in 0..n {
            let unvisited = (0..n).filter(|&j| !visited[j]);
            let next = lowest_min(unvisited, |j| match at {
                None => from_start[j],
                Some(a) => between[a * n + j],
            });
            visited[next] = true;
            route.order.push(next);
            at = Some(next);
        }
        route.measure(from_start, between);
    }
}

/// The lowest candidate whose cost is within [`EPSILON`] of the smallest.
///
/// # Panics
/// If there is no candidate.
fn lowest_min(
    candidates: impl Iterator<Item = usize> + Clone,
    cost: impl Fn(usize) -> f64,
) -> usize {
    let min = candidates.clone().map(&cost).fold(f64::INFINITY, f64::min);
    candidates
        .into_iter()
        .find(|&j| cost(j) <= min + EPSILON)
        .expect("a candidate")
}

/// The set bits of `s`, ascending.
fn bits(s: usize) -> impl Iterator<Item = usize> + Clone {
    let mut s = s;
    std::iter::from_fn(move || {
        (s != 0).then(|| {
            let i = s.trailing_zeros() as usize;
            s &= s - 1;
            i
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::grid::Connectivity;
    use crate::ground::grid::Grid;
    use proptest::prelude::*;

    /// Every permutation in lexicographic order.
    fn permutations(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        let mut p: Vec<usize> = (0..n).collect();
        loop {
            out.push(p.clone());
            // Next permutation in lexicographic order.
            let Some(i) = (0..n - 1).rev().find(|&i| p[i] < p[i + 1]) else {
                return out;
            };
            let j = (i + 1..n).rev().find(|&j| p[j] > p[i]).unwrap();
            p.swap(i, j);
            p[i + 1..].reverse();
        }
    }

    fn total(order: &[usize], from_start: &[f64], between: &[f64]) -> f64 {
        Route::along(order.to_vec(), from_start, between).total
    }

    /// Distances as small integers (so ties are frequent), some of them infinite.
    fn arb_instance(max_n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
        (0..=max_n).prop_flat_map(|n| {
            let value = prop_oneof![8 => (0u8..4).prop_map(f64::from), 1 => Just(f64::INFINITY)];
            (
                prop::collection::vec(value.clone(), n),
                prop::collection::vec(value, n * n),
            )
                .prop_map(move |(from_start, raw)| {
                    let mut between = vec![0.0; n * n];
                    for i in 0..n {
                        for j in 0..i {
                            between[i * n + j] = raw[i * n + j];
                            between[j * n + i] = raw[i * n + j];
                        }
                    }
                    (from_start, between)
                })
        })
    }

    #[test]
    fn no_waypoint_is_an_empty_route() {
        assert_eq!(optimal(&[], &[]), Route::empty());
        assert_eq!(greedy(&[], &[]), Route::empty());
    }

    #[test]
    fn optimal_beats_greedy_where_greedy_is_lured() {
        // Start at 0 on a line; waypoints at 1, -2 and 4. Greedy goes 1, -2, 4 (1 + 3 + 6 = 10);
        // the best open path goes -2 first then sweeps right (2 + 3 + 3 = 8).
        let pos = [1.0f64, -2.0, 4.0];
        let from_start: Vec<f64> = pos.iter().map(|p| p.abs()).collect();
        let between: Vec<f64> = (0..9).map(|k| (pos[k / 3] - pos[k % 3]).abs()).collect();
        let g = greedy(&from_start, &between);
        assert_eq!((g.order.as_slice(), g.total), ([0, 1, 2].as_slice(), 10.0));
        let o = optimal(&from_start, &between);
        assert_eq!(o.order, vec![1, 0, 2]);
        assert_eq!(o.legs, vec![2.0, 3.0, 3.0]);
        assert_eq!(o.total, 8.0);
    }

    #[test]
    fn eleven_waypoints_on_a_line_are_swept_in_order() {
        let n: usize = 11;
        let from_start: Vec<f64> = (1..=n).map(|i| i as f64).collect();
        let between: Vec<f64> = (0..n * n).map(|k| (k / n).abs_diff(k % n) as f64).collect();
        let o = optimal(&from_start, &between);
        assert_eq!(o.order, (0..n).collect::<Vec<_>>());
        assert_eq!(o.total, n as f64);
    }

    proptest! {
        #[test]
        fn optimal_equals_brute_force((from_start, between) in arb_instance(6)) {
            let n = from_start.len();
            let perms = permutations(n);
            let best = perms.iter().map(|p| total(p, &from_start, &between)).fold(f64::INFINITY, f64::min);
            let expected = perms
                .iter()
                .find(|p| total(p, &from_start, &between) <= best + 1e-9)
                .unwrap();
            let route = optimal(&from_start, &between);
            prop_assert_eq!(&route.order, expected);
            prop_assert_eq!(route.legs.iter().sum::<f64>(), route.total);
            prop_assert!(route.total == best || (route.total - best).abs() <= 1e-9);
        }

        #[test]
        fn optimal_equals_brute_force_on_real_distances(
            n in 0usize..=6,
            points in prop::collection::vec((0u32..6, 0u32..6), 7),
            eight in any::<bool>(),
        ) {
            // Manhattan or octile distances between lattice points: symmetric, triangular, with
            // many ties, which under octile are sums of sqrt 2 that round differently by order.
            let c = if eight { Connectivity::Eight } else { Connectivity::Four };
            let grid = Grid::open(6, 6, c);
            let d = |a: (u32, u32), b: (u32, u32)| grid.open_distance(grid.tile(a.0, a.1), grid.tile(b.0, b.1));
            let start = points[n];
            let from_start: Vec<f64> = points[..n].iter().map(|&p| d(start, p)).collect();
            let between: Vec<f64> = (0..n * n).map(|k| d(points[k / n], points[k % n])).collect();
            let perms = permutations(n);
            let best = perms.iter().map(|p| total(p, &from_start, &between)).fold(f64::INFINITY, f64::min);
            let expected = perms.iter().find(|p| total(p, &from_start, &between) <= best + 1e-9).unwrap();
            prop_assert_eq!(&optimal(&from_start, &between).order, expected);
        }

        /// One orderer and one route reused over many plans (as a gatherer does) answer as
        /// fresh ones.
        #[test]
        fn reused_scratch_changes_nothing(
            instances in prop::collection::vec(arb_instance(6), 1..6),
        ) {
            let (mut orderer, mut route) = (Orderer::default(), Route::empty());
            for (from_start, between) in &instances {
                orderer.optimal(from_start, between, &mut route);
                prop_assert_eq!(&route, &optimal(from_start, between));
                orderer.greedy(from_start, between, &mut route);
                prop_assert_eq!(&route, &greedy(from_start, between));
            }
        }

        #[test]
        fn greedy_takes_the_nearest_next((from_start, between) in arb_instance(8)) {
            let n = from_start.len();
            let route = greedy(&from_start, &between);
            let mut sorted = route.order.clone();
            sorted.sort_unstable();
            prop_assert_eq!(sorted, (0..n).collect::<Vec<_>>());
            let mut at: Option<usize> = None;
            for (k, &next) in route.order.iter().enumerate() {
                let dist = |j: usize| at.map_or(from_start[j], |a| between[a * n + j]);
                let left = &route.order[k..];
                let nearest = left.iter().map(|&j| dist(j)).fold(f64::INFINITY, f64::min);
                let lowest = left.iter().copied().filter(|&j| dist(j) <= nearest + 1e-9).min().unwrap();
                prop_assert_eq!(next, lowest);
                prop_assert_eq!(route.legs[k], dist(next));
                at = Some(next);
            }
            prop_assert_eq!(route.legs.iter().sum::<f64>(), route.total);
        }
    }
}
