//! What an explorer's known map would be, kept as the last tick each role's disc was seen
//! around each tile: the state an explorer holds instead of a map while a frontier field from
//! outside its process answers for it (`explore.rs`, [`crate::maps::frontier::SharedField`]).
//!
//! A map's stamps are the last tick any disc covering each tile was seen, and discs are
//! applied in tick order, so a disc seen again around the same centre by the same role leaves
//! nothing of its earlier sighting: the map is the discs of these last sightings applied in
//! tick order ([`Sightings::into_batch`]), exactly. One store a sighting instead of a disc's
//! rows (500 discs a tick with 500 agents, every tick, for a map nobody reads).

use crate::ground::grid::Tile;
use crate::ground::ids::Role;
use crate::maps::team_map::Seen;

const ROLES: [Role; 3] = [Role::Hunter, Role::Gatherer, Role::Generalist];

fn index(role: Role) -> usize {
    match role {
        Role::Hunter => 0,
        Role::Gatherer => 1,
        Role::Generalist => 2,
    }
}

/// The last sighting of every role's disc around every tile.
#[derive(Clone, Debug)]
pub(crate) struct Sightings {
    /// By role: 1 + the tick of the last sighting around each tile (0: none), allocated at a
    /// role's first sighting.
    last: [Vec<u32>; 3],
    tiles: usize,
    /// The latest tick noted (sightings come in tick order).
    latest: u32,
}

impl Sightings {
    pub fn new(tiles: usize) -> Self {
        Sightings {
            last: Default::default(),
            tiles,
            latest: 0,
        }
    }

    /// Whether a sighting of `tick` comes in tick order (one that does not cannot be noted:
    /// the caller builds the map first).
    #[inline]
    pub fn in_order(&self, tick: u32) -> bool {
        tick >= self.latest
    }

    /// A disc seen, in tick order (a centre off the grid is none: the caller checks).
    #[inline]
    pub fn note(&mut self, s: Seen) {
        debug_assert!(self.in_order(s.tick));
        self.latest = s.tick;
        let v = &mut self.last[index(s.role)];
        if v.is_empty() {
            v.resize(self.tiles, 0);
        }
        if let Some(x) = v.get_mut(s.centre as usize) {
            *x = s.tick.saturating_add(1);
        }
    }

    /// The updates that build the same map from an empty one, in tick order.
    pub fn into_batch(self) -> Vec<Seen> {
        let mut out: Vec<Seen> = ROLES
            .iter()
            .zip(&self.last)
            .flat_map(|(&role, v)| {
                v.iter()
                    .enumerate()
                    .filter(|&(_, &x)| x > 0)
                    .map(move |(c, &x)| Seen {
                        tick: x - 1,
                        role,
                        centre: c as Tile,
                    })
            })
            .collect();
        out.sort_by_key(|s| s.tick);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::grid::Connectivity;
    use crate::ground::grid::Grid;
    use crate::ground::params::Params;
    use crate::maps::known_map::Discs;
    use crate::maps::known_map::KnownMap;
    use proptest::prelude::*;

    proptest! {
        /// The map the sightings rebuild is the map the same updates make applied one by one.
        #[test]
        fn rebuild_equals_the_map_of_every_update(
            ticks in proptest::collection::vec(
                proptest::collection::vec((0u32..100, 0u8..3), 0..8),
                1..25,
            ),
            forget in proptest::option::of(1u32..6),
        ) {
            let grid = Grid::open(10, 10, Connectivity::Four);
            let mut params = Params::paper();
            params.gatherer_sensing_radius = 1.5;
            let discs = Discs::new(&params);
            let mut eager = KnownMap::new(grid.len(), forget);
            let mut lazy = Sightings::new(grid.len());
            for (tick, updates) in ticks.iter().enumerate() {
                for &(centre, role) in updates {
                    let s = Seen { tick: tick as u32, role: ROLES[role as usize], centre };
                    eager.see_disc(&grid, discs.of(s.role), centre, s.tick);
                    lazy.note(s);
                }
            }
            let mut rebuilt = KnownMap::new(grid.len(), forget);
            for s in lazy.into_batch() {
                rebuilt.see_disc(&grid, discs.of(s.role), s.centre, s.tick);
            }
            prop_assert_eq!(rebuilt, eager);
        }
    }
}
