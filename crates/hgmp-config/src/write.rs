//! A mission's parameters written back as a config file that reads as the same `Params`: every
//! key of the model with its value (a key left out where leaving it out is its value: no range,
//! no obstacles), and a map as a MovingAI file beside it. `hgmp replay --faults-out` writes one,
//! so that what happened in a recorded mission can be run again as a planned case.

use hgmp_model::params::{Obstacles, Params};

use crate::Mission;
use crate::table::KEYS;

/// The keys that say what the grid is; with a map, only `grid.map`.
const GRID: [&str; 4] = ["grid.width", "grid.height", "grid.obstacles", "grid.map"];

/// The config text of `params` (dotted keys, in the table's order); a mission on a map names
/// `map_file` (its path relative to the config file) for `grid.map`, whose text is
/// [`map_text`].
pub fn mission_text(params: &Params, map_file: &str) -> String {
    let mission = Mission {
        params: params.clone(),
        ..Mission::defaults()
    };
    let mut out = String::new();
    for k in KEYS
        .iter()
        .filter(|k| k.model().is_some() || k.name() == "grid.map")
    {
        let name = k.name();
        let text = if GRID.contains(&name) {
            match (&params.obstacles, name) {
                (Obstacles::Map { .. }, "grid.map") => format!("{map_file:?}"),
                (Obstacles::Map { .. }, _) | (_, "grid.map") => continue,
                (Obstacles::None, "grid.obstacles") => continue,
                _ => k.value_text(&mission),
            }
        } else if name == "comms.range" && params.comms.range.is_none() {
            continue;
        } else {
            k.value_text(&mission)
        };
        out.push_str(&format!("{name} = {text}\n"));
    }
    out
}

/// The MovingAI text of the map of a mission on one (none otherwise).
pub fn map_text(params: &Params) -> Option<String> {
    let Obstacles::Map { blocked, .. } = &params.obstacles else {
        return None;
    };
    let (w, h) = (params.grid_width as usize, params.grid_height as usize);
    let mut out = format!("type octile\nheight {h}\nwidth {w}\nmap\n");
    for row in blocked.chunks(w.max(1)).take(h) {
        out.extend(row.iter().map(|&b| if b { '@' } else { '.' }));
        out.push('\n');
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn again(p: &Params) -> Params {
        let dir = std::env::temp_dir().join(format!("hgmp-write-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let map = dir.join("m.map");
        if let Some(text) = map_text(p) {
            std::fs::write(&map, text).unwrap();
        }
        let text = mission_text(p, "m.map");
        let back = crate::parse(&text, &dir, &[]).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let _ = std::fs::remove_dir_all(&dir);
        back
    }

    #[test]
    fn a_mission_written_reads_back_the_same() {
        let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut cases = vec![Params::paper()];
        for file in [
            "config/reference.toml",
            "config/single-type.toml",
            "config/obstacles.toml",
        ] {
            cases.push(crate::load(&repo.join(file), &[]).unwrap());
        }
        let mut lossy = Params::paper();
        lossy.comms.loss = 0.125;
        lossy.comms.range = Some(12.5);
        lossy.comms.latency_to_hunter = 2;
        lossy.comms.timeout = 9;
        lossy.obstacles = Obstacles::Random { density: 0.2 };
        lossy.generalists = 3;
        lossy.seed = 123_456_789_012;
        cases.push(lossy);
        for p in &cases {
            let mut back = again(p);
            if let (Obstacles::Map { name, .. }, Obstacles::Map { name: b, .. }) =
                (&p.obstacles, &mut back.obstacles)
            {
                // The map's name is the file it was read from.
                *b = name.clone();
            }
            assert_eq!(&back, p);
        }
    }
}
