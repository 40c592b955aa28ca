//! The grid: tiles, blocked tiles and the moves between them. Tiles are `u32` indices in row-major
//! order (`y * width + x`); every tie in the model that depends on position is broken by this
//! index, so iteration orders here are part of the model's determinism.

use serde::Serialize;
use thiserror::Error;

/// A tile index, `y * width + x`.
pub type Tile = u32;

/// Cost of a diagonal step under 8-connectivity.
pub const DIAGONAL: f64 = std::f64::consts::SQRT_2;

/// Moves allowed on the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Connectivity {
    /// Up, down, left, right; every step costs 1.
    Four,
    /// Also diagonals, which cost sqrt 2 and may not cut a blocked corner.
    Eight,
}

/// A map that does not fit the grid it is for.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum GridError {
    #[error("the map is {got_w}x{got_h}, but the parameters say {want_w}x{want_h}")]
    MapSize {
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
}

/// A rectangular grid of free and blocked tiles.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    width: u32,
    height: u32,
    blocked: Vec<bool>,
    connectivity: Connectivity,
    all_free: bool,
}

impl Grid {
    /// A grid from a row-major blocked mask of `width * height` entries.
    ///
    /// # Panics
    /// If the mask has the wrong length (callers build it from validated parameters).
    pub fn new(width: u32, height: u32, blocked: Vec<bool>, connectivity: Connectivity) -> Self {
        assert_eq!(
            blocked.len(),
            (width as usize) * (height as usize),
            "mask size"
        );
        let all_free = blocked.iter().all(|b| !b);
        Grid {
            width,
            height,
            blocked,
            connectivity,
            all_free,
        }
    }

    /// A grid with no blocked tile.
    pub fn open(width: u32, height: u32, connectivity: Connectivity) -> Self {
        Self::new(
            width,
            height,
            vec![false; (width as usize) * (height as usize)],
            connectivity,
        )
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn connectivity(&self) -> Connectivity {
        self.connectivity
    }

    /// Number of tiles, free or not.
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    /// True when no tile is blocked: distances are then closed-form (Manhattan or octile).
    pub fn all_free(&self) -> bool {
        self.all_free
    }

    pub fn tile(&self, x: u32, y: u32) -> Tile {
        y * self.width + x
    }

    pub fn xy(&self, t: Tile) -> (u32, u32) {
        (t % self.width, t / self.width)
    }

    pub fn contains(&self, t: Tile) -> bool {
        (t as usize) < self.blocked.len()
    }

    pub fn is_free(&self, t: Tile) -> bool {
        !self.blocked[t as usize]
    }

    /// The blocked mask, row-major.
    pub fn blocked_mask(&self) -> &[bool] {
        &self.blocked
    }

    /// Free tiles on the outer border, ascending.
    pub fn border_tiles(&self) -> Vec<Tile> {
        let (w, h) = (self.width, self.height);
        let mut out = Vec::new();
        for y in 0..h {
            let row = y * w;
            if y == 0 || y + 1 == h {
                out.extend((row..row + w).filter(|&t| self.is_free(t)));
            } else {
                // The first and the last tile of the row (one tile if the grid is one wide).
                for t in [row, row + w - 1] {
                    if self.is_free(t) && out.last() != Some(&t) {
                        out.push(t);
                    }
                }
            }
        }
        out
    }

    /// Number of free tiles.
    pub fn free_count(&self) -> usize {
        if self.all_free {
            self.len()
        } else {
            self.blocked.iter().filter(|b| !**b).count()
        }
    }

    /// Free tiles, ascending.
    pub fn free_tiles(&self) -> Vec<Tile> {
        (0..self.len() as Tile)
            .filter(|&t| self.is_free(t))
            .collect()
    }

    /// Euclidean distance between tile centres.
    pub fn euclid(&self, a: Tile, b: Tile) -> f64 {
        let (ax, ay) = self.xy(a);
        let (bx, by) = self.xy(b);
        let dx = ax as f64 - bx as f64;
        let dy = ay as f64 - by as f64;
        (dx * dx + dy * dy).sqrt()
    }

    /// The closed-form distance on an open grid (Manhattan or octile).
    pub fn open_distance(&self, a: Tile, b: Tile) -> f64 {
        let (ax, ay) = self.xy(a);
        let (bx, by) = self.xy(b);
        let dx = ax.abs_diff(bx);
        let dy = ay.abs_diff(by);
        match self.connectivity {
            Connectivity::Four => (dx + dy) as f64,
            Connectivity::Eight => {
                let (lo, hi) = (dx.min(dy), dx.max(dy));
                (hi - lo) as f64 + lo as f64 * DIAGONAL
            }
        }
    }

    /// The tiles one legal step away from `t` with the step's cost, in ascending tile order.
    /// Blocked tiles are never neighbours; a diagonal step needs both orthogonal tiles free.
    #[inline]
    pub fn neighbors(&self, t: Tile) -> Neighbors {
        let (x, y) = self.xy(t);
        let mut out = Neighbors {
            items: [(0, 0.0); 8],
            len: 0,
        };
        if self.connectivity == Connectivity::Four {
            // The same moves in the same order as the general loop below, without its checks.
            let w = self.width;
            let free = |n: Tile| !self.blocked[n as usize];
            let mut len = 0;
            for (ok, n) in [
                (y > 0, t.wrapping_sub(w)),
                (x > 0, t.wrapping_sub(1)),
                (x + 1 < w, t + 1),
                (y + 1 < self.height, t + w),
            ] {
                if ok && free(n) {
                    out.items[len] = (n, 1.0);
                    len += 1;
                }
            }
            out.len = len;
            return out;
        }
        let (w, h) = (self.width as i64, self.height as i64);
        let free = |dx: i64, dy: i64| {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            nx >= 0 && ny >= 0 && nx < w && ny < h && !self.blocked[(ny * w + nx) as usize]
        };
        // Ascending tile index: row above (dx -1, 0, 1), same row (-1, +1), row below.
        for dy in [-1i64, 0, 1] {
            for dx in [-1i64, 0, 1] {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let diagonal = dx != 0 && dy != 0;
                if diagonal && self.connectivity == Connectivity::Four {
                    continue;
                }
                if !free(dx, dy) {
                    continue;
                }
                if diagonal && !(free(dx, 0) && free(0, dy)) {
                    continue;
                }
                let n = ((y as i64 + dy) * w + (x as i64 + dx)) as Tile;
                out.items[out.len] = (n, if diagonal { DIAGONAL } else { 1.0 });
                out.len += 1;
            }
        }
        out
    }

    /// The cost of a step from `a` to `b`, or `None` if it is not one legal step.
    pub fn step_cost(&self, a: Tile, b: Tile) -> Option<f64> {
        if !self.contains(a) || !self.contains(b) {
            return None;
        }
        if self.connectivity == Connectivity::Four {
            // `b` is one of the four orthogonal neighbours of `a`, and free.
            let ((ax, ay), (bx, by)) = (self.xy(a), self.xy(b));
            return (ax.abs_diff(bx) + ay.abs_diff(by) == 1 && self.is_free(b)).then_some(1.0);
        }
        self.neighbors(a)
            .into_iter()
            .find(|&(n, _)| n == b)
            .map(|(_, c)| c)
    }
}

/// Up to eight neighbours of a tile, without allocation.
#[derive(Clone, Copy, Debug)]
pub struct Neighbors {
    items: [(Tile, f64); 8],
    len: usize,
}

impl Neighbors {
    pub fn as_slice(&self) -> &[(Tile, f64)] {
        &self.items[..self.len]
    }
}

impl IntoIterator for Neighbors {
    type Item = (Tile, f64);
    type IntoIter = std::iter::Take<std::array::IntoIter<(Tile, f64), 8>>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.into_iter().take(self.len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_are_ascending_and_respect_corners() {
        let mut blocked = vec![false; 9];
        blocked[1] = true; // tile above the centre
        let g = Grid::new(3, 3, blocked, Connectivity::Eight);
        let n: Vec<Tile> = g.neighbors(4).into_iter().map(|(t, _)| t).collect();
        // 0 and 2 need tile 1 free (corner cutting), so only 3, 5, 6, 7, 8 remain.
        assert_eq!(n, vec![3, 5, 6, 7, 8]);
        let g4 = Grid::open(3, 3, Connectivity::Four);
        let n4: Vec<Tile> = g4.neighbors(4).into_iter().map(|(t, _)| t).collect();
        assert_eq!(n4, vec![1, 3, 5, 7]);
        assert_eq!(g4.neighbors(0).as_slice().len(), 2);
    }

    #[test]
    fn border_tiles_and_steps_match_their_definitions() {
        for (w, h) in [(1, 1), (1, 4), (4, 1), (2, 3), (5, 4)] {
            for c in [Connectivity::Four, Connectivity::Eight] {
                let blocked = (0..w * h).map(|t| t % 3 == 1).collect();
                let g = Grid::new(w, h, blocked, c);
                let border: Vec<Tile> = (0..g.len() as Tile)
                    .filter(|&t| {
                        let (x, y) = g.xy(t);
                        g.is_free(t) && (x == 0 || y == 0 || x + 1 == w || y + 1 == h)
                    })
                    .collect();
                assert_eq!(g.border_tiles(), border, "{w}x{h}");
                assert_eq!(g.free_count(), g.free_tiles().len());
                for a in 0..g.len() as Tile + 1 {
                    for b in 0..g.len() as Tile + 1 {
                        let by_neighbours = (g.contains(a) && g.contains(b))
                            .then(|| g.neighbors(a).into_iter().find(|&(n, _)| n == b))
                            .flatten()
                            .map(|(_, cost)| cost);
                        assert_eq!(g.step_cost(a, b), by_neighbours, "{w}x{h} {a} -> {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn open_distance_is_manhattan_or_octile() {
        let g = Grid::open(10, 10, Connectivity::Four);
        assert_eq!(g.open_distance(g.tile(1, 1), g.tile(4, 3)), 5.0);
        let g8 = Grid::open(10, 10, Connectivity::Eight);
        let d = g8.open_distance(g8.tile(1, 1), g8.tile(4, 3));
        assert!((d - (1.0 + 2.0 * DIAGONAL)).abs() < 1e-12);
    }
}
