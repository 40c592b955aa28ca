//! The ring just beyond a sensing disc, where the authors' code marks its frontiers (SPEC section
//! 3, `hunter.frontier_kind = "rim"`): for a disc of the tiles at Euclidean distance d < r from
//! its centre, the tiles at r <= d < r + 1. An agent marks the unknown free tiles of its ring as
//! it passes; the known map keeps the marks (`KnownMap::mark_rim`).

use crate::ground::grid::{Grid, Tile};

/// The ring around a disc of one radius, as offsets from the centre.
#[derive(Clone, Debug)]
pub struct Rim {
    /// Ascending tile order: by `dy`, then `dx`.
    offsets: Vec<(i32, i32)>,
    /// The largest `|dx|` or `|dy|`: a centre this far from every edge needs no clipping.
    reach: i32,
}

impl Rim {
    /// The ring beyond the disc of `radius` (tiles at `radius <= d < radius + 1`).
    pub fn new(radius: f64) -> Self {
        let r = (radius + 1.0).ceil() as i32;
        let (inner, outer) = (radius * radius, (radius + 1.0) * (radius + 1.0));
        let mut offsets = Vec::new();
        for dy in -r..=r {
            for dx in -r..=r {
                let d2 = (dx * dx + dy * dy) as f64;
                if d2 >= inner && d2 < outer {
                    offsets.push((dx, dy));
                }
            }
        }
        let reach = offsets
            .iter()
            .map(|&(dx, dy)| dx.abs().max(dy.abs()))
            .max()
            .unwrap_or(0);
        Rim { offsets, reach }
    }

    /// [`Rim::tiles`] as calls `f(tile)`, without clipping a ring that lies inside the grid
    /// (the usual case).
    #[inline]
    pub(crate) fn for_each(&self, grid: &Grid, centre: Tile, mut f: impl FnMut(Tile)) {
        let (cx, cy) = grid.xy(centre);
        let (cx, cy) = (cx as i32, cy as i32);
        let (w, h) = (grid.width() as i32, grid.height() as i32);
        let r = self.reach;
        if cx >= r && cx + r < w && cy >= r && cy + r < h {
            let c = centre as i32;
            for &(dx, dy) in &self.offsets {
                f((c + dy * w + dx) as Tile);
            }
        } else {
            self.tiles(grid, centre).for_each(f);
        }
    }

    /// The tiles of the ring around `centre` that lie on the grid, ascending.
    pub fn tiles(&self, grid: &Grid, centre: Tile) -> impl Iterator<Item = Tile> + '_ {
        let (cx, cy) = grid.xy(centre);
        let (w, h) = (grid.width() as i32, grid.height() as i32);
        self.offsets.iter().filter_map(move |&(dx, dy)| {
            let (x, y) = (cx as i32 + dx, cy as i32 + dy);
            (x >= 0 && y >= 0 && x < w && y < h).then(|| (y * w + x) as Tile)
        })
    }

    /// How many tiles the whole ring has.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::grid::Connectivity;

    // The ring against the sensing disc is in tests/rim.rs (the disc is a layer above).
    #[test]
    fn the_ring_is_the_tiles_at_its_distance_and_for_each_walks_them() {
        let g = Grid::open(21, 21, Connectivity::Four);
        let c = g.tile(10, 10);
        // A gatherer's disc of radius 1 is its own tile: its ring is the 8 neighbours.
        assert_eq!(Rim::new(1.0).len(), 8);
        // Radius 3: 9 <= dx^2 + dy^2 < 16, the tiles at Chebyshev distance 3 but the corners.
        let ring: Vec<Tile> = Rim::new(3.0).tiles(&g, c).collect();
        assert_eq!(ring.len(), 20);
        let cheb = |t: Tile| {
            let (x, y) = g.xy(t);
            (x as i32 - 10).abs().max((y as i32 - 10).abs())
        };
        assert!(ring.iter().all(|&t| cheb(t) == 3));
        // Clipped at a corner of the grid.
        assert_eq!(Rim::new(1.0).tiles(&g, 0).count(), 3);
        for r in [1.0, 3.0] {
            let rim = Rim::new(r);
            for c in 0..g.len() as Tile {
                let mut each = Vec::new();
                rim.for_each(&g, c, |t| each.push(t));
                assert_eq!(each, rim.tiles(&g, c).collect::<Vec<_>>(), "centre {c}");
            }
        }
    }
}
