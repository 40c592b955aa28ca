//! Exact shortest-path searches on the grid: nearest goal (frontier search) with the first step
//! toward it, full distance fields, and connected regions. Breadth-first under 4-connectivity,
//! Dijkstra under 8-connectivity. Scratch buffers are reused so a search allocates nothing after
//! warm-up; caching distances between calls is `distance.rs`'s job, not this one's.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};

use crate::ground::grid::Connectivity;
use crate::ground::grid::{Grid, Tile};

mod frontier;
mod rings;

pub use rings::Rules;

/// Path lengths closer than this are equal. Under 8-connectivity the same length summed in a
/// different order can differ in its last bits; every tie in the model must ignore that.
pub const EPSILON: f64 = 1e-9;

/// The goal a search found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Found {
    pub goal: Tile,
    /// The lowest-index neighbour of the start that begins a shortest path to `goal`.
    pub first_step: Tile,
    pub distance: f64,
}

/// A Dijkstra queue entry. `BinaryHeap` is a max-heap, so the order is reversed: the smallest
/// distance pops first, then (between equal distances) the lowest tile.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Open {
    pub dist: f64,
    pub tile: Tile,
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .dist
            .total_cmp(&self.dist)
            .then_with(|| other.tile.cmp(&self.tile))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Open {}

/// Reusable scratch space for searches on grids of one size. It grows if a larger grid is
/// searched; a search then allocates nothing.
///
/// Tiles are marked with a generation number instead of being cleared, so starting a search
/// costs nothing however large the grid: `nearest` is called every tick by every hunter and
/// usually stops a few tiles from its start.
#[derive(Clone, Debug)]
pub struct Searcher {
    generation: u32,
    /// `reached[t] == generation`: `t` has a distance (and first step) in this search.
    reached: Vec<u32>,
    /// `settled[t] == generation`: Dijkstra has popped `t`; its distance is final.
    settled: Vec<u32>,
    dist: Vec<f64>,
    first: Vec<Tile>,
    /// Breadth-first queue: every tile reached, in order; `head` walks it.
    queue: Vec<Tile>,
    /// The frontier search's queue: every tile reached, with its first step (`frontier.rs`).
    trail: Vec<(Tile, Tile)>,
    /// A ring's frontiers, in scan order (`rings.rs`).
    ring: Vec<Tile>,
    heap: BinaryHeap<Open>,
    /// Tiles reached by the last search (the work it did).
    reached_count: usize,
}

impl Searcher {
    pub fn new(tiles: usize) -> Self {
        Searcher {
            generation: 0,
            reached: vec![0; tiles],
            // Made by the first search that keeps them (`keep_all`): the frontier search and a
            // 4-connected distance field never do.
            settled: Vec::new(),
            dist: Vec::new(),
            first: Vec::new(),
            queue: Vec::new(),
            trail: Vec::new(),
            ring: Vec::new(),
            heap: BinaryHeap::new(),
            reached_count: 0,
        }
    }

    /// The nearest tile other than `start`, by path distance through `passable` tiles (ties:
    /// lowest tile index), for which `is_goal` holds; `None` if none can be reached.
    ///
    /// The search enters only free tiles for which `passable` holds, so a goal is itself
    /// passable; `start` need not be. Distances within [`EPSILON`] are equal.
    pub fn nearest(
        &mut self,
        grid: &Grid,
        start: Tile,
        passable: impl Fn(Tile) -> bool,
        is_goal: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        self.begin(grid.len());
        self.keep_all(grid.len());
        match grid.connectivity() {
            Connectivity::Four => self.nearest_bfs(grid, start, passable, is_goal),
            Connectivity::Eight => self.nearest_dijkstra(grid, start, passable, is_goal),
        }
    }

    /// Distance from `source` to every tile over free tiles; `f64::INFINITY` where unreachable.
    /// The grid is undirected, so this is also the distance from every tile to `source`. A
    /// blocked `source` reaches nothing, itself included.
    pub fn distance_field(&mut self, grid: &Grid, source: Tile) -> Vec<f64> {
        let mut field = vec![f64::INFINITY; grid.len()];
        self.fill_field(grid, source, &mut field);
        field
    }

    /// Like [`Searcher::distance_field`], but into `field` (resized to the grid), so that a
    /// caller that recycles its buffers allocates nothing.
    pub fn distance_field_into(&mut self, grid: &Grid, source: Tile, field: &mut Vec<f64>) {
        field.clear();
        field.resize(grid.len(), f64::INFINITY);
        self.fill_field(grid, source, field);
    }

    /// Start a search: a new generation marks every tile unreached.
    fn begin(&mut self, tiles: usize) {
        if self.reached.len() < tiles {
            self.reached.resize(tiles, 0);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            // After 2^32 searches the old marks would read as current again.
            self.reached.fill(0);
            self.settled.fill(0);
            self.generation = 1;
        }
        self.queue.clear();
        self.heap.clear();
        self.reached_count = 0;
    }

    /// The settled marks, distances and first steps, for the searches that keep them (read only
    /// where the marks say so; a mark of 0 is never a search's generation).
    fn keep_all(&mut self, tiles: usize) {
        if self.dist.len() < tiles {
            self.settled.resize(tiles, 0);
            self.dist.resize(tiles, 0.0);
            self.first.resize(tiles, 0);
        }
    }

    /// Tiles the last [`Searcher::nearest`] reached: how much work it did.
    pub fn reached(&self) -> usize {
        self.reached_count
    }

    /// `t` is reached (for a search that keeps no distance or first step per tile).
    fn mark(&mut self, t: Tile) {
        self.reached_count += 1;
        self.reached[t as usize] = self.generation;
    }

    fn reach(&mut self, t: Tile, dist: f64, first: Tile) {
        let i = t as usize;
        self.reached_count += 1;
        self.reached[i] = self.generation;
        self.dist[i] = dist;
        self.first[i] = first;
    }

    fn is_reached(&self, t: Tile) -> bool {
        self.reached[t as usize] == self.generation
    }

    /// Dijkstra's step from the settled tile `u` to the neighbours that `enter` lets in: a
    /// shorter distance replaces the tile's distance and first step, an equal one (within
    /// EPSILON) keeps the lower first step, so ties go to the lowest first step.
    fn relax(&mut self, grid: &Grid, start: Tile, u: Tile, enter: &impl Fn(Tile) -> bool) {
        let (du, fu) = (self.dist[u as usize], self.first[u as usize]);
        for (n, cost) in grid.neighbors(u) {
            let ni = n as usize;
            if self.settled[ni] == self.generation || !enter(n) {
                continue;
            }
            let dn = du + cost;
            let fn_ = if u == start { n } else { fu };
            if !self.is_reached(n) || dn < self.dist[ni] - EPSILON {
                self.reach(n, dn, fn_);
                self.heap.push(Open { dist: dn, tile: n });
            } else if dn <= self.dist[ni] + EPSILON && fn_ < self.first[ni] {
                self.first[ni] = fn_;
            }
        }
    }

    /// Breadth-first, layer by layer. Neighbours are expanded in ascending order and a tile
    /// keeps the first step of the first parent that reaches it, so (by induction over the
    /// layers, whose queue order is sorted by first step) it holds the lowest first step of any
    /// shortest path. The layer of the first goal is completed to find its lowest-index goal.
    fn nearest_bfs(
        &mut self,
        grid: &Grid,
        start: Tile,
        passable: impl Fn(Tile) -> bool,
        is_goal: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        self.reach(start, 0.0, start);
        self.queue.push(start);
        let mut best: Option<(Tile, f64)> = None;
        let mut head = 0;
        while let Some(&u) = self.queue.get(head) {
            head += 1;
            let du = self.dist[u as usize];
            // Goals at distance d are all found while layer d - 1 is expanded.
            if best.is_some_and(|(_, d)| du >= d) {
                break;
            }
            let fu = self.first[u as usize];
            for (n, _) in grid.neighbors(u) {
                if self.is_reached(n) || !passable(n) {
                    continue;
                }
                let dn = du + 1.0;
                self.reach(n, dn, if u == start { n } else { fu });
                if is_goal(n) && best.is_none_or(|(g, _)| n < g) {
                    best = Some((n, dn));
                }
                self.queue.push(n);
            }
        }
        best.map(|(goal, distance)| Found {
            goal,
            first_step: self.first[goal as usize],
            distance,
        })
    }

    /// Dijkstra. A tile's first step becomes the lowest among all parents that reach it within
    /// [`EPSILON`] of its distance; since every step costs at least 1, those parents are settled
    /// before it, so its first step is final when it is settled. Goals are tested when settled;
    /// after the first, only tiles within [`EPSILON`] of its distance are still candidates, and
    /// all of them are already reached, so nothing more is expanded.
    fn nearest_dijkstra(
        &mut self,
        grid: &Grid,
        start: Tile,
        passable: impl Fn(Tile) -> bool,
        is_goal: impl Fn(Tile) -> bool,
    ) -> Option<Found> {
        self.reach(start, 0.0, start);
        self.heap.push(Open {
            dist: 0.0,
            tile: start,
        });
        let mut best: Option<(Tile, f64)> = None;
        while let Some(Open { tile: u, .. }) = self.heap.pop() {
            let ui = u as usize;
            if self.settled[ui] == self.generation {
                continue;
            }
            self.settled[ui] = self.generation;
            let du = self.dist[ui];
            if let Some((g, d)) = best {
                if du > d + EPSILON {
                    break;
                }
                if u < g && is_goal(u) {
                    best = Some((u, d));
                }
                continue;
            }
            if u != start && is_goal(u) {
                best = Some((u, du));
                continue;
            }
            self.relax(grid, start, u, &passable);
        }
        best.map(|(goal, _)| Found {
            goal,
            first_step: self.first[goal as usize],
            distance: self.dist[goal as usize],
        })
    }

    /// `field` has the grid's length and is all INFINITY; it doubles as the visited mark.
    fn fill_field(&mut self, grid: &Grid, source: Tile, field: &mut [f64]) {
        if !grid.is_free(source) {
            return;
        }
        self.begin(grid.len());
        field[source as usize] = 0.0;
        match grid.connectivity() {
            Connectivity::Four => {
                self.queue.push(source);
                let mut head = 0;
                while let Some(&u) = self.queue.get(head) {
                    head += 1;
                    let dn = field[u as usize] + 1.0;
                    for (n, _) in grid.neighbors(u) {
                        if field[n as usize] == f64::INFINITY {
                            field[n as usize] = dn;
                            self.queue.push(n);
                        }
                    }
                }
            }
            Connectivity::Eight => {
                self.keep_all(grid.len());
                // Same relaxation rule as `nearest_dijkstra`, so both give the same lengths.
                self.heap.push(Open {
                    dist: 0.0,
                    tile: source,
                });
                while let Some(Open { tile: u, .. }) = self.heap.pop() {
                    let ui = u as usize;
                    if self.settled[ui] == self.generation {
                        continue;
                    }
                    self.settled[ui] = self.generation;
                    let du = field[ui];
                    for (n, cost) in grid.neighbors(u) {
                        let ni = n as usize;
                        if self.settled[ni] == self.generation {
                            continue;
                        }
                        let dn = du + cost;
                        if field[ni] == f64::INFINITY || dn < field[ni] - EPSILON {
                            field[ni] = dn;
                            self.heap.push(Open { dist: dn, tile: n });
                        }
                    }
                }
            }
        }
    }
}

/// The grid with every free tile outside its largest connected free region blocked (ties: the
/// region holding the lowest tile index), so that every free tile can reach every other.
/// Regions are connected by the grid's own moves (`Grid::neighbors`).
pub fn largest_region(grid: &Grid) -> Grid {
    const NONE: u32 = u32::MAX;
    let mut region = vec![NONE; grid.len()];
    let mut queue = VecDeque::new();
    // Regions are labelled in order of their lowest tile, so a strict `>` keeps the earlier one
    // on a tie.
    let (mut best, mut best_size, mut next) = (NONE, 0usize, 0u32);
    for t in 0..grid.len() as Tile {
        if !grid.is_free(t) || region[t as usize] != NONE {
            continue;
        }
        let label = next;
        next += 1;
        region[t as usize] = label;
        queue.push_back(t);
        let mut size = 0;
        while let Some(u) = queue.pop_front() {
            size += 1;
            for (n, _) in grid.neighbors(u) {
                if region[n as usize] == NONE {
                    region[n as usize] = label;
                    queue.push_back(n);
                }
            }
        }
        if size > best_size {
            (best, best_size) = (label, size);
        }
    }
    let blocked = region.iter().map(|&r| r != best || r == NONE).collect();
    Grid::new(grid.width(), grid.height(), blocked, grid.connectivity())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Reference shortest paths: Bellman-Ford relaxation to a fixed point, entering only tiles
    /// that `enter` allows. Slow and obviously right.
    pub(crate) fn reference_field(
        grid: &Grid,
        source: Tile,
        enter: impl Fn(Tile) -> bool,
    ) -> Vec<f64> {
        let mut d = vec![f64::INFINITY; grid.len()];
        d[source as usize] = 0.0;
        loop {
            let mut changed = false;
            for u in 0..grid.len() as Tile {
                if d[u as usize] == f64::INFINITY {
                    continue;
                }
                for (n, c) in grid.neighbors(u) {
                    if n != source && enter(n) && d[u as usize] + c < d[n as usize] - EPSILON {
                        d[n as usize] = d[u as usize] + c;
                        changed = true;
                    }
                }
            }
            if !changed {
                return d;
            }
        }
    }

    pub(crate) fn arb_grid() -> impl Strategy<Value = Grid> {
        arb_grid_up_to(8)
    }

    /// Grids up to `side` x `side`, both connectivities, up to half the tiles blocked.
    pub(crate) fn arb_grid_up_to(side: u32) -> impl Strategy<Value = Grid> {
        (
            1u32..=side,
            1u32..=side,
            any::<bool>(),
            0u8..=5,
            prop::collection::vec(0u8..10, (side * side) as usize),
        )
            .prop_map(|(w, h, eight, density, noise)| {
                let blocked = noise[..(w * h) as usize]
                    .iter()
                    .map(|&r| r < density)
                    .collect();
                let c = if eight {
                    Connectivity::Eight
                } else {
                    Connectivity::Four
                };
                Grid::new(w, h, blocked, c)
            })
    }

    fn close(a: f64, b: f64) -> bool {
        a == b || (a - b).abs() <= 1e-9
    }

    #[test]
    fn bfs_first_step_is_the_lowest_of_equal_paths() {
        // From the top-left corner to the bottom-right of an open 3x3 grid: both 1 (right) and
        // 3 (down) begin shortest paths; 1 is lower. Goal tiles 5 and 7 tie; 5 is lower.
        let g = Grid::open(3, 3, Connectivity::Four);
        let mut s = Searcher::new(g.len());
        let f = s.nearest(&g, 0, |_| true, |t| t == 8).unwrap();
        assert_eq!((f.goal, f.first_step, f.distance), (8, 1, 4.0));
        let f = s.nearest(&g, 0, |_| true, |t| t == 5 || t == 7).unwrap();
        assert_eq!((f.goal, f.first_step, f.distance), (5, 1, 3.0));
        let f = s.nearest(&g, 0, |t| t != 1, |t| t == 5).unwrap();
        assert_eq!((f.goal, f.first_step, f.distance), (5, 3, 3.0));
        assert_eq!(s.nearest(&g, 0, |t| t != 1 && t != 3, |_| true), None);
        assert_eq!(s.nearest(&g, 0, |_| true, |t| t == 0), None);
    }

    #[test]
    fn dijkstra_first_step_is_the_lowest_of_equal_paths() {
        // On an open 4x3 grid, from 0 to tile (3, 1): a diagonal then two straight steps, in
        // either order; the lowest first step is 1 (straight right), not 5 (diagonal).
        let g = Grid::open(4, 3, Connectivity::Eight);
        let mut s = Searcher::new(g.len());
        let goal = g.tile(3, 1);
        let f = s.nearest(&g, 0, |_| true, |t| t == goal).unwrap();
        assert_eq!((f.goal, f.first_step), (goal, 1));
        assert!(close(f.distance, 2.0 + crate::ground::grid::DIAGONAL));
    }

    #[test]
    fn largest_region_keeps_the_lowest_of_equal_regions() {
        // Two regions of two tiles each, split by a wall in column 2; the left one holds tile 0.
        let blocked = [false, false, true, false, false].to_vec();
        let g = Grid::new(5, 1, blocked, Connectivity::Four);
        let r = largest_region(&g);
        assert_eq!(r.free_tiles(), vec![0, 1]);
        // A bigger region wins whatever its position.
        let g = Grid::new(
            5,
            1,
            [false, true, false, false, false].to_vec(),
            Connectivity::Four,
        );
        assert_eq!(largest_region(&g).free_tiles(), vec![2, 3, 4]);
    }

    #[test]
    fn diagonal_gaps_split_regions_only_without_corner_cutting() {
        // Tiles 0 and 3 of a 2x2 grid touch only diagonally across two blocked corners.
        let blocked = [false, true, true, false].to_vec();
        let four = Grid::new(2, 2, blocked.clone(), Connectivity::Four);
        let eight = Grid::new(2, 2, blocked, Connectivity::Eight);
        assert_eq!(largest_region(&four).free_tiles(), vec![0]);
        assert_eq!(largest_region(&eight).free_tiles(), vec![0]);
        assert_eq!(Searcher::new(4).distance_field(&eight, 0)[3], f64::INFINITY);
    }

    proptest! {
        #[test]
        fn distance_field_matches_reference(grid in arb_grid(), pick in any::<u32>()) {
            let source = pick % grid.len() as u32;
            let mut s = Searcher::new(grid.len());
            let field = s.distance_field(&grid, source);
            if grid.is_free(source) {
                let reference = reference_field(&grid, source, |_| true);
                for t in 0..grid.len() {
                    prop_assert!(close(field[t], reference[t]), "tile {t}: {} vs {}", field[t], reference[t]);
                }
            } else {
                prop_assert!(field.iter().all(|d| *d == f64::INFINITY));
            }
            let mut into = vec![7.0; 3];
            s.distance_field_into(&grid, source, &mut into);
            prop_assert_eq!(into, field);
        }

        #[test]
        fn nearest_matches_reference(
            grid in arb_grid(),
            pick in any::<u32>(),
            pass_bits in any::<u64>(),
            goal_bits in any::<u64>(),
        ) {
            let start = pick % grid.len() as u32;
            // Mostly passable, a few goals.
            let passable = |t: Tile| (pass_bits >> (t % 64)) & 1 == 1 || t.is_multiple_of(3);
            let is_goal = |t: Tile| (goal_bits >> (t % 64)) & 3 == 0;
            let mut s = Searcher::new(0);
            // A searcher reused after an unrelated search must answer like a fresh one.
            s.nearest(&grid, start, |_| true, |_| false);
            let found = s.nearest(&grid, start, passable, is_goal);
            prop_assert_eq!(found, Searcher::new(grid.len()).nearest(&grid, start, passable, is_goal));

            let enter = |t: Tile| passable(t) && grid.is_free(t);
            let from_start = reference_field(&grid, start, enter);
            let goals: Vec<Tile> = (0..grid.len() as Tile)
                .filter(|&t| t != start && is_goal(t) && from_start[t as usize].is_finite())
                .collect();
            let Some(min) = goals.iter().map(|&t| from_start[t as usize]).reduce(f64::min) else {
                prop_assert_eq!(found, None);
                return Ok(());
            };
            let goal = *goals.iter().find(|&&t| from_start[t as usize] <= min + 1e-9).unwrap();
            let found = found.unwrap();
            prop_assert_eq!(found.goal, goal);
            prop_assert!(close(found.distance, min));
            // The lowest neighbour of the start from which the rest of a shortest path leads on.
            let to_goal = reference_field(&grid, goal, enter);
            let first = grid
                .neighbors(start)
                .into_iter()
                .find(|&(n, c)| enter(n) && close(c + to_goal[n as usize], min))
                .map(|(n, _)| n);
            prop_assert_eq!(Some(found.first_step), first);
        }

        #[test]
        fn largest_region_is_connected_and_maximal(grid in arb_grid()) {
            let r = largest_region(&grid);
            let free = r.free_tiles();
            prop_assert!(free.iter().all(|&t| grid.is_free(t)));
            let Some(&first) = free.first() else {
                prop_assert!(grid.free_tiles().is_empty());
                return Ok(());
            };
            let within = reference_field(&r, first, |_| true);
            prop_assert!(free.iter().all(|&t| within[t as usize].is_finite()));
            // No region of the original grid is larger, and none as large starts lower.
            for t in grid.free_tiles() {
                let d = reference_field(&grid, t, |_| true);
                let size = d.iter().filter(|x| x.is_finite()).count();
                let lowest = (0..grid.len()).find(|&i| d[i].is_finite()).unwrap() as Tile;
                prop_assert!(size < free.len() || (size == free.len() && lowest >= first));
            }
        }
    }
}
