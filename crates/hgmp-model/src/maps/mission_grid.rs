//! The grid a mission plays on, from its parameters: open, with random obstacles drawn from the
//! map's own stream, or a map file's mask, then kept to the largest connected free region
//! ([`search::largest_region`]) so that every free tile is reachable.

use crate::ground::grid::{Grid, GridError};
use crate::ground::params::{Obstacles, Params};
use crate::ground::rng::{self, Stream};
use crate::maps::search;
use rand::RngExt;

/// The mission's grid: the obstacles of the parameters, restricted to the largest connected
/// free region so that every free tile is reachable.
pub fn mission_grid(params: &Params) -> Result<Grid, GridError> {
    let (w, h) = (params.grid_width, params.grid_height);
    let n = (w as usize) * (h as usize);
    let blocked = match &params.obstacles {
        Obstacles::None => return Ok(Grid::open(w, h, params.connectivity)),
        Obstacles::Random { density } => {
            let mut rng = rng::stream(params.seed, Stream::Map);
            (0..n).map(|_| rng.random::<f64>() < *density).collect()
        }
        Obstacles::Map { blocked, .. } => {
            if blocked.len() != n {
                return Err(GridError::MapSize {
                    got_w: 0,
                    got_h: 0,
                    want_w: w,
                    want_h: h,
                });
            }
            blocked.clone()
        }
    };
    Ok(search::largest_region(&Grid::new(
        w,
        h,
        blocked,
        params.connectivity,
    )))
}
