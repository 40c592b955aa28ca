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

use std::collections::BinaryHeap;

use crate::ground::grid::Connectivity;
use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::Role;
use crate::maps::known_map::KnownMap;
use crate::maps::search::{EPSILON, Found, Open};
use crate::maps::shortcuts::Shortcuts;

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
    /// The search's queue: a list read from the front (`head`), never popped.
    queue: Vec<Tile>,
    heap: BinaryHeap<Open>,
    /// Frontier tiles at the field's tick.
    frontiers: usize,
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
        let at = known.at(tick);
        self.known.extend((0..n as Tile).map(|t| at.is_known(t)));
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
                    self.queue.push(t as Tile);
                }
            }
        }
        self.frontiers = self.queue.len();
        let kn = &self.known;
        let passable = |t: Tile| kn[t as usize];
        match grid.connectivity() {
            Connectivity::Four => {
                // Layer by layer: every tile of layer d is expanded before any of layer d + 1,
                // so a tile's label is final (the lowest of its parents') when it is expanded.
                // The neighbours of `grid.neighbors`, in its order, without its array.
                let (w, h) = (grid.width(), grid.height());
                let mut head = 0;
                while let Some(&u) = self.queue.get(head) {
                    head += 1;
                    let (du, lu) = (self.dist[u as usize], self.label[u as usize]);
                    let dn = du + 1.0;
                    let (x, y) = (u % w, u / w);
                    for (ok, v) in [
                        (y > 0, u.wrapping_sub(w)),
                        (x > 0, u.wrapping_sub(1)),
                        (x + 1 < w, u + 1),
                        (y + 1 < h, u + w),
                    ] {
                        if !ok || !grid.is_free(v) {
                            continue;
                        }
                        let vi = v as usize;
                        if self.dist[vi] == f64::INFINITY {
                            if passable(v) {
                                self.dist[vi] = dn;
                                self.label[vi] = lu;
                                self.queue.push(v);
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
        nearest_in(&self.dist, &self.label, grid, start)
    }

    /// The field's distances and labels, tile by tile (for a copy another process reads with
    /// [`nearest_in`]).
    pub fn parts(&self) -> (&[f64], &[Tile]) {
        (&self.dist, &self.label)
    }

    /// How many frontier tiles the map had.
    pub fn frontiers(&self) -> usize {
        self.frontiers
    }
}

/// Fewest explorers (hunters and generalists) for which the multi-process world publishes a
/// field of the team's map: with a handful, their own searches cost less than the world's field
/// on its critical path (the paper's 4 hunters on 100 x 100).
pub const SHARED_FIELD_MIN: u32 = 32;

/// Whether the multi-process world publishes a field for this mission: frontier rules the field
/// answers for ([`Shortcuts`]), a perfect network (with an imperfect one each explorer hears its
/// own set of shares) and enough explorers.
pub fn publishes_field(p: &crate::ground::params::Params) -> bool {
    let explorers = match p.scheme {
        crate::ground::params::Scheme::HunterGatherer => p.hunters,
        crate::ground::params::Scheme::SingleType => p.generalists,
    };
    Shortcuts::of(p).field && p.comms.is_perfect() && explorers >= SHARED_FIELD_MIN
}

/// A frontier field kept outside this process (the multi-process runtime's world computes one
/// a tick for the team's map, from the board's shares). `nearest` answers as
/// [`FrontierField::nearest`] on the field of the map whose updates have `digest`
/// ([`MapDigest`]) at `tick`, or None when it holds no field of exactly that map: the caller
/// then searches its own map, which gives the same answer.
pub trait SharedField: Send + Sync + std::fmt::Debug {
    fn nearest(
        &self,
        grid: &Grid,
        tick: u32,
        digest: MapDigest,
        from: Tile,
    ) -> Option<Option<Found>>;
}

/// An order-free digest of a known map's updates (every disc `(tick, role, centre)` applied
/// since it was empty): maps with equal digests got the same updates, so (applied tick after
/// tick) they are the same map. Two sums of a 64-bit mix of each update: a chance match of a
/// different set is 1 in 2^128.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MapDigest(pub u64, pub u64);

impl MapDigest {
    pub fn add(&mut self, tick: u32, role: Role, centre: Tile) {
        let r = match role {
            Role::Hunter => 0u64,
            Role::Gatherer => 1,
            Role::Generalist => 2,
        };
        let key = (u64::from(tick) << 34) | (r << 32) | u64::from(centre);
        self.0 = self.0.wrapping_add(mix(key));
        self.1 = self.1.wrapping_add(mix(key ^ 0x9e37_79b9_7f4a_7c15));
    }
}

/// splitmix64's finaliser.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// [`FrontierField::nearest`] on a field's `parts`, wherever they are. Also None when they are
/// not a field of this grid (the caller searches instead): a copy read while it was rewritten
/// is thrown away by its reader, but what was read from it must not panic.
pub fn nearest_in(dist: &[f64], label: &[Tile], grid: &Grid, start: Tile) -> Option<Option<Found>> {
    if dist.len() != grid.len() || label.len() != grid.len() {
        return None;
    }
    if *dist.get(start as usize)? == 0.0 {
        return None;
    }
    let neighbours = grid.neighbors(start);
    let via = |&(n, cost): &(Tile, f64)| {
        let d = dist[n as usize];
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
        .map(|(n, _)| label[n as usize])
        .min()?;
    let first_step = neighbours
        .as_slice()
        .iter()
        .filter_map(via)
        .filter(on_best)
        .map(|(n, _)| n)
        .find(|&n| label[n as usize] == goal)?;
    Some(Some(Found {
        goal,
        first_step,
        distance: best,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::search::Searcher;
    use proptest::prelude::*;

    #[test]
    fn map_digests_ignore_order_and_tell_updates_apart() {
        let updates = [
            (3, Role::Hunter, 40),
            (3, Role::Gatherer, 41),
            (4, Role::Hunter, 40),
        ];
        let (mut a, mut b) = (MapDigest::default(), MapDigest::default());
        for &(t, r, c) in &updates {
            a.add(t, r, c);
        }
        for &(t, r, c) in updates.iter().rev() {
            b.add(t, r, c);
        }
        assert_eq!(a, b);
        for (t, r, c) in [
            (3, Role::Generalist, 40),
            (5, Role::Hunter, 40),
            (3, Role::Hunter, 39),
        ] {
            let mut c2 = a;
            c2.add(t, r, c);
            assert_ne!(c2, a);
            let mut d = MapDigest::default();
            d.add(t, r, c);
            assert!(!updates.iter().any(|&u| {
                let mut e = MapDigest::default();
                e.add(u.0, u.1, u.2);
                e == d
            }));
        }
    }

    /// Grids up to 16x16, both connectivities, up to half the tiles blocked.
    fn arb_grid() -> impl Strategy<Value = Grid> {
        crate::maps::search::tests::arb_grid_up_to(16)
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
