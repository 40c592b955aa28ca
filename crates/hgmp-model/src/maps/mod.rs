//! Maps and searches: the team's known map, the searches over a grid (paths, distances, regions,
//! frontiers), the frontier field, the mission's grid, and what a host hands its explorers to
//! share ([`sharing`]: team maps, a frontier field from outside). It imports only `ground`.

pub mod distance;
pub mod frontier;
pub mod known_map;
pub mod mission_grid;
pub mod rim;
pub mod search;
pub mod sharing;
pub mod shortcuts;
pub(crate) mod sightings;
pub mod team_map;
