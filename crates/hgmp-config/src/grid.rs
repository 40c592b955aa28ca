//! The `[grid]` section: size, connectivity and obstacles, from the keys or from a map file.
//! Also says how many tasks fit, since `tasks.count` must stay below the free tiles.

use std::path::Path;

use hgmp_model::limits::{self, GRID_SIDE};
use hgmp_model::map::parse_movingai;
use hgmp_model::params::{Connectivity, Obstacles};

use crate::error::ConfigError;
use crate::fields::Fields;
use crate::raw::RawGrid;
use crate::schema::{show_f64, show_str};

/// The validated grid, and the bound it sets on the number of tasks.
pub(crate) struct GridSpec {
    pub width: u32,
    pub height: u32,
    pub connectivity: Connectivity,
    pub obstacles: Obstacles,
    /// The largest task count that leaves a free tile.
    pub max_tasks: u64,
    /// Why, for messages: "fewer than the 4000 free tiles of map ...".
    pub max_tasks_reason: String,
}

pub(crate) fn resolve(
    raw: &RawGrid,
    f: &Fields<'_>,
    base_dir: &Path,
) -> Result<GridSpec, ConfigError> {
    let connectivity = match raw.connectivity.unwrap_or(4) {
        4 => Connectivity::Four,
        8 => Connectivity::Eight,
        other => {
            return Err(ConfigError::NotAllowed {
                origin: f.origins.of("grid.connectivity"),
                key: "grid.connectivity".to_owned(),
                value: other.to_string(),
                allowed: "4, 8".to_owned(),
            });
        }
    };
    match &raw.map {
        Some(name) => from_map(raw, name, connectivity, f, base_dir),
        None => from_keys(raw, connectivity, f),
    }
}

fn from_keys(
    raw: &RawGrid,
    connectivity: Connectivity,
    f: &Fields<'_>,
) -> Result<GridSpec, ConfigError> {
    let width = f.uint("grid.width", raw.width, 100, GRID_SIDE.0..=GRID_SIDE.1, "")?;
    let height = f.uint(
        "grid.height",
        raw.height,
        100,
        GRID_SIDE.0..=GRID_SIDE.1,
        "",
    )?;
    let tiles = u64::from(width) * u64::from(height);
    if tiles < 2 {
        return Err(f.conflict(
            &["grid.width", "grid.height"],
            format!(
                "`grid.width` = {width} and `grid.height` = {height} make {tiles} tile; a mission needs at least 2 tiles"
            ),
        ));
    }
    let density = f.number(
        "grid.obstacles",
        raw.obstacles,
        0.0,
        |p| (0.0..limits::OBSTACLE_DENSITY_BELOW).contains(&p),
        "0 <= p < 0.9",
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
    Ok(GridSpec {
        width,
        height,
        connectivity,
        obstacles,
        max_tasks,
        max_tasks_reason: reason,
    })
}

fn from_map(
    raw: &RawGrid,
    name: &str,
    connectivity: Connectivity,
    f: &Fields<'_>,
    base_dir: &Path,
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
    if let Some(p) = raw.obstacles
        && p != 0.0
    {
        return Err(f.conflict(
            &["grid.obstacles", "grid.map"],
            format!(
                "`grid.obstacles` = {} cannot be combined with `grid.map` = {}: the map's blocked tiles are \
                 the obstacles (leave `grid.obstacles` out)",
                show_f64(p),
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
        ("grid.width", raw.width, map.width, "wide"),
        ("grid.height", raw.height, map.height, "high"),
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
    Ok(GridSpec {
        width: map.width,
        height: map.height,
        connectivity,
        obstacles: Obstacles::Map {
            name: name.to_owned(),
            blocked: map.blocked,
        },
        max_tasks: free.saturating_sub(1),
        max_tasks_reason: format!("fewer than the {free} free tiles of map {}", show_str(name)),
    })
}
