//! The authors' frontier rules (SPEC section 3): a hunter that weighs only the frontiers of the
//! first square ring around it that holds one (`hunter.frontier_search = "rings"`), and
//! frontiers that are rim tiles, unknown (`hunter.frontier_kind = "rim"`). One search serves
//! every rule: the goal of lowest rank among the goals nearest by path, the rank being the
//! ring's scan order or the tile index.
//!
//! The ring of Chebyshev radius k around (x, y) is scanned by offset along a side, from -k to
//! +k, and at equal offset by side: x + k, x - k, y + k, y - k; a corner is found with the first
//! side it is on. The search of rings plans on the mission's grid, unknown tiles included (as
//! the authors' planner, and HGMP's gatherers): on an open grid its distances are closed-form.
//! The nearest frontier by path (HGMP's rule) crosses known tiles only, and ends on a rim tile.
//! When none of a ring's frontiers can be reached (a grid in pieces), the next ring with a
//! reachable one is taken: the search that found none has reached every tile it can, so the
//! later rings are read from it.

use super::{EPSILON, Found, Open, Searcher};
use crate::ground::grid::{Connectivity, Grid, Tile};
use crate::ground::params::{FrontierKind, FrontierSearch};
use crate::maps::known_map::KnownMap;

/// How a mission's explorers choose their frontier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rules {
    pub search: FrontierSearch,
    pub kind: FrontierKind,
}

impl Rules {
    /// Nearest edge frontier by path, ties lowest tile index (the paper's rule, searched by
    /// `Searcher::nearest_frontier`).
    pub fn is_paper(&self) -> bool {
        self.search == FrontierSearch::Path && self.kind == FrontierKind::Edge
    }
}

/// The scan position of offset (`dx`, `dy`) in the ring of radius `k`, if it lies on it.
fn ring_rank(dx: i64, dy: i64, k: i64) -> Option<u32> {
    if dx.abs().max(dy.abs()) != k {
        return None;
    }
    let at = |offset: i64, side: i64| ((offset + k) * 4 + side) as u32;
    [
        (dx == k).then(|| at(dy, 0)),
        (dx == -k).then(|| at(dy, 1)),
        (dy == k).then(|| at(dx, 2)),
        (dy == -k).then(|| at(dx, 3)),
    ]
    .into_iter()
    .flatten()
    .min()
}

/// The tiles of the ring of radius `k` around `start` that lie on the grid and `keep` holds
/// for, in scan order, into `out` (cleared first): each offset's sides in turn, a corner only
/// on its first side (x - k, y + k is found on side y + k at offset -k, so side x - k stops
/// before +k; sides y + k and y - k skip the corners their offset +k, and for y - k -k,
/// reaches).
fn ring_into(grid: &Grid, start: Tile, k: i64, out: &mut Vec<Tile>, keep: impl Fn(Tile) -> bool) {
    out.clear();
    let (sx, sy) = grid.xy(start);
    let (sx, sy) = (i64::from(sx), i64::from(sy));
    let (w, h) = (i64::from(grid.width()), i64::from(grid.height()));
    let mut visit = |x: i64, y: i64| {
        if x >= 0 && y >= 0 && x < w && y < h {
            let t = (y * w + x) as Tile;
            if keep(t) {
                out.push(t);
            }
        }
    };
    for o in -k..=k {
        visit(sx + k, sy + o);
        if o < k {
            visit(sx - k, sy + o);
            visit(sx + o, sy + k);
            if o > -k {
                visit(sx + o, sy - k);
            }
        }
    }
}

/// The nearest of `candidates` (in scan order) from `start` on an open grid, the first among
/// equals, and the lowest-index neighbour that begins a shortest path to it: every distance
/// is closed-form there.
fn nearest_on_open(grid: &Grid, start: Tile, candidates: &[Tile]) -> Option<Found> {
    let mut best: Option<(Tile, f64)> = None;
    for &c in candidates {
        let d = grid.open_distance(start, c);
        if best.is_none_or(|(_, b)| d < b - EPSILON) {
            best = Some((c, d));
        }
    }
    let (goal, distance) = best?;
    let on_path =
        |&(n, cost): &(Tile, f64)| (cost + grid.open_distance(n, goal) - distance).abs() <= EPSILON;
    let (first_step, _) = *grid
        .neighbors(start)
        .as_slice()
        .iter()
        .find(|s| on_path(s))?;
    Some(Found {
        goal,
        first_step,
        distance,
    })
}

impl Searcher {
    /// The frontier `rules` choose from `start` on `known` at `tick`, among the frontiers for
    /// which `also` holds, and the first step toward it (the lowest-index neighbour that begins
    /// a shortest path to it). By path, paths cross known tiles and end on a rim frontier; by
    /// rings, they cross any free tile.
    pub fn ruled_frontier(
        &mut self,
        grid: &Grid,
        known: &KnownMap,
        tick: u32,
        start: Tile,
        rules: Rules,
        also: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        let rims = known.rims_at(tick);
        let is_frontier = |t: Tile| {
            (match rules.kind {
                FrontierKind::Edge => known.is_frontier(grid, t, tick),
                FrontierKind::Rim => rims.is_some_and(|r| r.is_frontier(grid, t)),
            }) && also(t)
        };
        match rules.search {
            FrontierSearch::Path => {
                let expand = |t: Tile| known.is_known(t, tick);
                let enter = |t: Tile| expand(t) || is_frontier(t);
                self.nearest_ranked(grid, start, enter, expand, |t| is_frontier(t).then_some(t))
            }
            FrontierSearch::Rings => self.ring_frontier(grid, start, is_frontier),
        }
    }

    /// The rule of rings: the first ring holding a frontier, its reachable frontiers by path on
    /// the grid, ties by scan order (module doc).
    fn ring_frontier(
        &mut self,
        grid: &Grid,
        start: Tile,
        is_frontier: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        let (sx, sy) = grid.xy(start);
        let (sx, sy) = (i64::from(sx), i64::from(sy));
        let (w, h) = (i64::from(grid.width()), i64::from(grid.height()));
        let widest = sx.max(w - 1 - sx).max(sy).max(h - 1 - sy);
        let mut searched = false;
        let mut candidates = std::mem::take(&mut self.ring);
        let mut found = None;
        for k in 1..=widest {
            ring_into(grid, start, k, &mut candidates, &is_frontier);
            if candidates.is_empty() {
                continue;
            }
            found = self.ring_goal(grid, start, k, &candidates, &is_frontier, &mut searched);
            if found.is_some() {
                break;
            }
        }
        self.ring = candidates;
        found
    }

    /// The goal among `candidates`, the frontiers of ring `k` in scan order, if one can be
    /// reached. The first ring to ask searches (`searched`); the later ones read that search.
    fn ring_goal(
        &mut self,
        grid: &Grid,
        start: Tile,
        k: i64,
        candidates: &[Tile],
        is_frontier: impl Fn(Tile) -> bool,
        searched: &mut bool,
    ) -> Option<Found> {
        if grid.all_free() {
            return nearest_on_open(grid, start, candidates);
        }
        if !*searched {
            *searched = true;
            let (sx, sy) = grid.xy(start);
            let (sx, sy) = (i64::from(sx), i64::from(sy));
            let rank = |t: Tile| {
                let (x, y) = grid.xy(t);
                let (dx, dy) = (i64::from(x) - sx, i64::from(y) - sy);
                ring_rank(dx, dy, k).filter(|_| is_frontier(t))
            };
            return self.nearest_ranked(grid, start, |_| true, |_| true, rank);
        }
        // Every tile the search could reach has its distance: the nearest of this ring's, the
        // first in scan order among equals.
        let mut best: Option<Tile> = None;
        for &t in candidates {
            if !self.is_reached(t) {
                continue;
            }
            let d = self.dist[t as usize];
            if best.is_none_or(|b| d < self.dist[b as usize] - EPSILON) {
                best = Some(t);
            }
        }
        best.map(|goal| Found {
            goal,
            first_step: self.first[goal as usize],
            distance: self.dist[goal as usize],
        })
    }

    /// Among the tiles other than `start` with a `rank`, those nearest by path, the lowest
    /// ranked; the search reaches the tiles `enter` allows and goes on only from those `expand`
    /// allows (and from `start`). Found none: it reached every tile it could, and
    /// `is_reached`, `dist` and `first` hold for them.
    fn nearest_ranked(
        &mut self,
        grid: &Grid,
        start: Tile,
        enter: impl Fn(Tile) -> bool,
        expand: impl Fn(Tile) -> bool,
        rank: impl Fn(Tile) -> Option<u32>,
    ) -> Option<Found> {
        self.begin(grid.len());
        self.keep_all(grid.len());
        self.reach(start, 0.0, start);
        let best = match grid.connectivity() {
            Connectivity::Four => self.ranked_bfs(grid, start, enter, expand, rank),
            Connectivity::Eight => self.ranked_dijkstra(grid, start, enter, expand, rank),
        };
        best.map(|goal| Found {
            goal,
            first_step: self.first[goal as usize],
            distance: self.dist[goal as usize],
        })
    }

    /// Breadth-first, as `nearest_bfs` (whose first steps are the lowest, by the order of its
    /// layers): the layer of the first goal is completed for its lowest-ranked goal.
    fn ranked_bfs(
        &mut self,
        grid: &Grid,
        start: Tile,
        enter: impl Fn(Tile) -> bool,
        expand: impl Fn(Tile) -> bool,
        rank: impl Fn(Tile) -> Option<u32>,
    ) -> Option<Tile> {
        self.queue.push(start);
        let mut best: Option<(u32, Tile, f64)> = None;
        let mut head = 0;
        while let Some(&u) = self.queue.get(head) {
            head += 1;
            let du = self.dist[u as usize];
            if best.is_some_and(|(_, _, d)| du >= d) {
                break;
            }
            if u != start && !expand(u) {
                continue;
            }
            let fu = self.first[u as usize];
            for (n, _) in grid.neighbors(u) {
                if self.is_reached(n) || !enter(n) {
                    continue;
                }
                let dn = du + 1.0;
                self.reach(n, dn, if u == start { n } else { fu });
                if let Some(r) = rank(n)
                    && best.is_none_or(|(b, _, _)| r < b)
                {
                    best = Some((r, n, dn));
                }
                self.queue.push(n);
            }
        }
        best.map(|(_, goal, _)| goal)
    }

    /// Dijkstra, as `nearest_dijkstra`: after the first goal, the goals within [`EPSILON`] of
    /// its distance (all reached by then) compete by rank.
    fn ranked_dijkstra(
        &mut self,
        grid: &Grid,
        start: Tile,
        enter: impl Fn(Tile) -> bool,
        expand: impl Fn(Tile) -> bool,
        rank: impl Fn(Tile) -> Option<u32>,
    ) -> Option<Tile> {
        self.heap.push(Open {
            dist: 0.0,
            tile: start,
        });
        let mut best: Option<(u32, Tile, f64)> = None;
        while let Some(Open { tile: u, .. }) = self.heap.pop() {
            let ui = u as usize;
            if self.settled[ui] == self.generation {
                continue;
            }
            self.settled[ui] = self.generation;
            let du = self.dist[ui];
            if let Some((b, _, d)) = best {
                if du > d + EPSILON {
                    break;
                }
                if let Some(r) = rank(u).filter(|&r| r < b) {
                    best = Some((r, u, d));
                }
                continue;
            }
            if u != start {
                if let Some(r) = rank(u) {
                    best = Some((r, u, du));
                    continue;
                }
                if !expand(u) {
                    continue;
                }
            }
            self.relax(grid, start, u, &enter);
        }
        best.map(|(_, goal, _)| goal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

    /// Path lengths from `start` by relaxation to a fixed point: a path crosses only `start`
    /// and the tiles `expand` allows, and enters those `enter` allows. Slow and obviously right.
    fn reference_dist(
        grid: &Grid,
        start: Tile,
        enter: impl Fn(Tile) -> bool,
        expand: impl Fn(Tile) -> bool,
    ) -> Vec<f64> {
        let mut d = vec![f64::INFINITY; grid.len()];
        d[start as usize] = 0.0;
        loop {
            let mut changed = false;
            for u in 0..grid.len() as Tile {
                if !d[u as usize].is_finite() || (u != start && !expand(u)) {
                    continue;
                }
                for (v, c) in grid.neighbors(u) {
                    let dv = d[u as usize] + c;
                    if v != start && enter(v) && dv < d[v as usize] - EPSILON {
                        d[v as usize] = dv;
                        changed = true;
                    }
                }
            }
            if !changed {
                return d;
            }
        }
    }

    /// What the rules choose, found the slow way: every reachable frontier with its distance
    /// (through known tiles by path, any free tile by rings), the first ring holding one
    /// (rings) or all (path), the nearest, ties by scan order (rings) or tile index (path), and
    /// the lowest neighbour of the start on a shortest path.
    fn reference(
        grid: &Grid,
        known: &KnownMap,
        tick: u32,
        start: Tile,
        rules: Rules,
        also: impl Fn(Tile) -> bool,
    ) -> Option<(Tile, Tile, f64)> {
        let rims = known.rims_at(tick);
        let is_frontier = |t: Tile| {
            (match rules.kind {
                FrontierKind::Edge => known.is_frontier(grid, t, tick),
                FrontierKind::Rim => rims.is_some_and(|r| r.is_frontier(grid, t)),
            }) && also(t)
        };
        let rings = rules.search == FrontierSearch::Rings;
        let expand = |t: Tile| rings || known.is_known(t, tick);
        let enter = |t: Tile| expand(t) || is_frontier(t);
        let d = reference_dist(grid, start, enter, expand);
        let (sx, sy) = grid.xy(start);
        let place = |t: Tile| {
            let (x, y) = grid.xy(t);
            let (dx, dy) = (i64::from(x) - i64::from(sx), i64::from(y) - i64::from(sy));
            let k = dx.abs().max(dy.abs());
            (k, ring_rank(dx, dy, k).unwrap_or(0))
        };
        let reachable: Vec<Tile> = (0..grid.len() as Tile)
            .filter(|&t| t != start && is_frontier(t) && d[t as usize].is_finite())
            .collect();
        let pool: Vec<Tile> = match rules.search {
            FrontierSearch::Path => reachable,
            FrontierSearch::Rings => {
                let k = reachable.iter().map(|&t| place(t).0).min()?;
                reachable.into_iter().filter(|&t| place(t).0 == k).collect()
            }
        };
        let nearest = pool.iter().map(|&t| d[t as usize]).reduce(f64::min)?;
        let goal = pool
            .into_iter()
            .filter(|&t| d[t as usize] <= nearest + EPSILON)
            .min_by_key(|&t| match rules.search {
                FrontierSearch::Path => (0, t),
                FrontierSearch::Rings => (place(t).1, t),
            })?;
        let first = grid.neighbors(start).into_iter().find(|&(n, c)| {
            if n == goal {
                return (c - d[goal as usize]).abs() <= EPSILON;
            }
            if !enter(n) || !expand(n) {
                return false;
            }
            let from_n = reference_dist(grid, n, enter, expand);
            (c + from_n[goal as usize] - d[goal as usize]).abs() <= 1e-9
        })?;
        Some((goal, first.0, d[goal as usize]))
    }

    #[test]
    fn the_scan_order_is_by_offset_then_side_corners_once() {
        let g = Grid::open(9, 9, Connectivity::Four);
        let c = g.tile(4, 4);
        let ring = |g: &Grid, c: Tile, k: i64| {
            let mut out = Vec::new();
            ring_into(g, c, k, &mut out, |_| true);
            out.into_iter()
        };
        let xy: Vec<(u32, u32)> = ring(&g, c, 1).map(|t| g.xy(t)).collect();
        // Offset -1: (x+1, y-1), (x-1, y-1), then (x-1, y+1) found on side y+1; (x, y-1) on
        // side y-1 at offset 0 comes after (x+1, y), (x-1, y), (x, y+1); offset +1: (x+1, y+1).
        assert_eq!(
            xy,
            [
                (5, 3),
                (3, 3),
                (3, 5),
                (5, 4),
                (3, 4),
                (4, 5),
                (4, 3),
                (5, 5)
            ]
        );
        for k in 1..5 {
            let tiles: Vec<Tile> = ring(&g, c, k).collect();
            assert_eq!(tiles.len(), 8 * k as usize);
            // In the order of their scan positions, each once.
            let ranks: Vec<u32> = tiles
                .iter()
                .map(|&t| {
                    let (x, y) = g.xy(t);
                    ring_rank(i64::from(x) - 4, i64::from(y) - 4, k).unwrap()
                })
                .collect();
            assert!(ranks.windows(2).all(|r| r[0] < r[1]), "k {k}: {ranks:?}");
        }
        // Clipped at the grid's corner.
        assert_eq!(ring(&g, 0, 2).count(), 5);
    }

    /// Cases in which, from some start, rings and path chose different rim frontiers: the
    /// rules were told apart (a case with no frontier, or a single one, tells nothing).
    static TOLD_APART: AtomicU32 = AtomicU32::new(0);
    const CASES: u32 = 64;

    #[test]
    fn the_rules_find_what_the_reference_finds() {
        every_case();
        let n = TOLD_APART.load(Relaxed);
        assert!(
            n >= CASES / 8,
            "rings and path chose differently in only {n} of {CASES} cases: the maps no \
             longer test the rules"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(CASES))]

        /// Every rule finds what the slow reference finds, on random grids (both
        /// connectivities, obstacles), known maps with forgetting and rim marks, and filters;
        /// the paper's rule also finds what the frontier search finds.
        fn every_case(
            grid in super::super::tests::arb_grid_up_to(10),
            stamps in proptest::collection::vec(0u32..12, 1..100),
            unknown_bits in any::<u64>(),
            marks in proptest::collection::vec((0u32..100, 0u32..14), 0..40),
            also_bits in any::<u64>(),
            tick in 0u32..14,
        ) {
            let mut known = KnownMap::with_rim(grid.len(), Some(6));
            for t in 0..grid.len() as Tile {
                if (unknown_bits >> (t % 64)) & 3 != 0 {
                    known.see(t, stamps[t as usize % stamps.len()]);
                }
            }
            for &(t, at) in &marks {
                known.mark_rim_tile(&grid, t % grid.len() as Tile, at);
            }
            let also = |t: Tile| (also_bits >> (t % 64)) & 3 != 0;
            let mut s = Searcher::new(grid.len());
            let mut told_apart = false;
            for start in 0..grid.len() as Tile {
                let rim = |search| Rules { search, kind: FrontierKind::Rim };
                let (a, b) = (
                    s.ruled_frontier(&grid, &known, tick, start, rim(FrontierSearch::Path), |_| true),
                    s.ruled_frontier(&grid, &known, tick, start, rim(FrontierSearch::Rings), |_| true),
                );
                told_apart |= a.zip(b).is_some_and(|(a, b)| a.goal != b.goal);
                for filter in [false, true] {
                    let keep = |t: Tile| !filter || also(t);
                    for search in [FrontierSearch::Path, FrontierSearch::Rings] {
                        for kind in [FrontierKind::Edge, FrontierKind::Rim] {
                            let rules = Rules { search, kind };
                            let got = s.ruled_frontier(&grid, &known, tick, start, rules, keep);
                            let want = reference(&grid, &known, tick, start, rules, keep);
                            prop_assert_eq!(got.map(|f| (f.goal, f.first_step)), want.map(|w| (w.0, w.1)), "start {} {:?}", start, rules);
                            if let (Some(f), Some(w)) = (got, want) {
                                prop_assert!((f.distance - w.2).abs() < 1e-9);
                            }
                            if rules.is_paper() {
                                let plain = Searcher::new(0).nearest_frontier(&grid, &known, tick, start, keep);
                                prop_assert_eq!(got, plain);
                            }
                        }
                    }
                }
            }
            if told_apart {
                TOLD_APART.fetch_add(1, Relaxed);
            }
        }
    }
}
