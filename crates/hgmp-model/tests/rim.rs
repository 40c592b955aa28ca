//! The rim of a sensing disc (where frontiers lie in reference mode) against the disc itself.

use hgmp_model::grid::{Connectivity, Grid, Tile};
use hgmp_model::known_map::Disc;
use hgmp_model::maps::rim::Rim;

#[test]
fn the_ring_lies_just_beyond_the_disc() {
    let g = Grid::open(21, 21, Connectivity::Four);
    let c = g.tile(10, 10);
    for r in [1.0, 1.5, 3.0, 4.2] {
        let disc: Vec<Tile> = Disc::new(r).tiles(&g, c).collect();
        let ring: Vec<Tile> = Rim::new(r).tiles(&g, c).collect();
        assert!(ring.iter().all(|t| !disc.contains(t)), "radius {r}");
        assert!(ring.windows(2).all(|w| w[0] < w[1]));
        // Every tile at distance < r + 1 is in the disc or the ring.
        let within = (0..g.len() as Tile)
            .filter(|&t| g.euclid(c, t) < r + 1.0)
            .count();
        assert_eq!(within, disc.len() + ring.len(), "radius {r}");
    }
}
