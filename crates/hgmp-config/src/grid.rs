//! The grid's rule: size and obstacles, from the keys or from a map file (whose size the keys may
//! only repeat). Also says how many tasks fit, since `tasks.count` must stay below the free tiles.

use std::path::Path;

use hgmp_model::limits::{self, GRID_SIDE};
use hgmp_model::map::parse_movingai;
use hgmp_model::params::{Obstacles, Params};

use crate::codec::Test;
use crate::error::ConfigError;
use crate::fields::Fields;
use crate::raw::Raw;
use crate::schema::{show_f64, show_str};

/// The bound the grid sets on the number of tasks.
pub(crate) struct GridSpec {
    /// The largest task count that leaves a free tile.
    pub max_tasks: u64,
    /// Why, for messages: "fewer than the 4000 free tiles of map ...".
    pub max_tasks_reason: String,
}

/// `grid.width`, `grid.height`, `grid.map` and `grid.obstacles` into `p`.
pub(crate) fn resolve(
    raw: &Raw,
    f: &Fields<'_>,
    base_dir: &Path,
    p: &mut Params,
) -> Result<GridSpec, ConfigError> {
    match raw.text("grid.map") {
        Some(name) => from_map(raw, name, f, base_dir, p),
        None => from_keys(raw, f, p),
    }
}

fn from_keys(raw: &Raw, f: &Fields<'_>, p: &mut Params) -> Result<GridSpec, ConfigError> {
    let side = |key, default| f.uint(key, raw.int(key), default, GRID_SIDE.0..=GRID_SIDE.1, "");
    let width = side("grid.width", p.grid_width)?;
    let height = side("grid.height", p.grid_height)?;
    let tiles = u64::from(width) * u64::from(height);
    if tiles < 2 {
        return Err(f.conflict(
            &["grid.width", "grid.height"],
            format!(
                "`grid.width` = {width} and `grid.height` = {height} make {tiles} tile; a mission needs at least 2 tiles"
            ),
        ));
    }
    let density = Test::Below(limits::OBSTACLE_DENSITY_BELOW).read(
        "grid.obstacles",
        raw.number("grid.obstacles"),
        0.0,
        f,
    )?;
    let (obstacles, max_tasks, reason) = if density > 0.0 {
        // Random obstacles are drawn later, from the seed: bound the count by the expected free
        // tiles so that a valid config does not fail for most seeds.
        let expected = tiles as f64 * (1.0 - density);
        let mut n = expected.ceil() as u64;
        while n > 0 && n as f64 >= expected {
            n -= 1;
        }
        let reason = format!(
            "fewer than the {expected:.0} free tiles expected on a {width} x {height} grid with obstacles = {}",
            show_f64(density)
        );
        (Obstacles::Random { density }, n, reason)
    } else {
        (
            Obstacles::None,
            tiles - 1,
            format!("fewer than the {tiles} tiles of the {width} x {height} grid"),
        )
    };
    (p.grid_width, p.grid_height, p.obstacles) = (width, height, obstacles);
    Ok(GridSpec {
        max_tasks,
        max_tasks_reason: reason,
    })
}

fn from_map(
    raw: &Raw,
    name: &str,
    f: &Fields<'_>,
    base_dir: &Path,
    p: &mut Params,
) -> Result<GridSpec, ConfigError> {
    let origin = f.origins.of("grid.map");
    if name.trim().is_empty() {
        return Err(ConfigError::NotAllowed {
            origin,
            key: "grid.map".to_owned(),
            value: show_str(name),
            allowed: "a path to a MovingAI .map file".to_owned(),
        });
    }
    if let Some(density) = raw.number("grid.obstacles")
        && density != 0.0
    {
        return Err(f.conflict(
            &["grid.obstacles", "grid.map"],
            format!(
                "`grid.obstacles` = {} cannot be combined with `grid.map` = {}: the map's blocked tiles are \
                 the obstacles (leave `grid.obstacles` out)",
                show_f64(density),
                show_str(name)
            ),
        ));
    }
    let path = base_dir.join(name);
    let text = crate::files::read_text(&path, crate::files::MAP).map_err(|error| {
        ConfigError::MapRead {
            origin: origin.clone(),
            value: show_str(name),
            path: path.clone(),
            error,
        }
    })?;
    let map = parse_movingai(&text).map_err(|error| ConfigError::Map {
        origin,
        value: show_str(name),
        path,
        error,
    })?;
    for (key, given, actual, dimension) in [
        ("grid.width", raw.int("grid.width"), map.width, "wide"),
        ("grid.height", raw.int("grid.height"), map.height, "high"),
    ] {
        if let Some(given) = given
            && given != i64::from(actual)
        {
            return Err(f.conflict(
                &[key, "grid.map"],
                format!(
                    "`{key}` = {given} differs from the map: `grid.map` = {} is {actual} tiles {dimension} \
                     (leave `{key}` out or set it to {actual})",
                    show_str(name)
                ),
            ));
        }
    }
    let free = map.free_tiles() as u64;
    if map.blocked.len() < 2 {
        return Err(f.conflict(
            &["grid.map"],
            format!(
                "`grid.map` = {} has 1 tile; a mission needs at least 2 tiles",
                show_str(name)
            ),
        ));
    }
    (p.grid_width, p.grid_height) = (map.width, map.height);
    p.obstacles = Obstacles::Map {
        name: name.to_owned(),
        blocked: map.blocked,
    };
    Ok(GridSpec {
        max_tasks: free.saturating_sub(1),
        max_tasks_reason: format!("fewer than the {free} free tiles of map {}", show_str(name)),
    })
}
