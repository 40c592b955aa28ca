//! `.map` files through the MovingAI parser, the grid the world builds from them, and the
//! config's `grid.map` key.
//!
//! Refused map: the error's line is a line of the file (or the one after its end, for "the file
//! ends here"), and the message says something. Accepted map: its mask has width x height tiles
//! within `MAX_SIDE`, and `build_grid` makes a grid of that size whose free tiles are free on
//! the map. Through the config, every error must pass `config::check_refused`.

use std::fs;
use std::path::PathBuf;

use hgmp_model::map::{MAX_SIDE, MapFile, parse_movingai};
use hgmp_model::params::{Connectivity, Obstacles, Params};
use hgmp_model::world::build_grid;

use crate::config;

/// Target `map_file`.
pub fn map_file(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        check_text(text);
    }
    through_config(data);
}

/// The parser and the grid, on map text.
pub fn check_text(text: &str) {
    match parse_movingai(text) {
        Ok(map) => check_map(&map),
        Err(e) => {
            let lines = text.split('\n').count();
            assert!(
                e.line >= 1 && e.line <= lines + 1,
                "error on line {} of a {lines}-line file: {e}",
                e.line
            );
            assert!(
                !e.message.trim().is_empty(),
                "empty message at line {}",
                e.line
            );
            assert!(
                e.to_string().starts_with(&format!("line {}: ", e.line)),
                "message does not start with its line: {e}"
            );
        }
    }
}

fn check_map(map: &MapFile) {
    assert!(
        (1..=MAX_SIDE).contains(&map.width) && (1..=MAX_SIDE).contains(&map.height),
        "accepted a {} x {} map",
        map.width,
        map.height
    );
    assert_eq!(
        map.blocked.len(),
        map.width as usize * map.height as usize,
        "mask size"
    );
    for connectivity in [Connectivity::Four, Connectivity::Eight] {
        let params = Params {
            grid_width: map.width,
            grid_height: map.height,
            connectivity,
            obstacles: Obstacles::Map {
                name: "fuzz.map".to_owned(),
                blocked: map.blocked.clone(),
            },
            ..Params::paper()
        };
        let grid = build_grid(&params).expect("a parsed map builds its grid");
        assert_eq!((grid.width(), grid.height()), (map.width, map.height));
        for t in grid.free_tiles() {
            assert!(!map.blocked[t as usize], "tile {t} is blocked on the map");
        }
    }
}

/// The bytes as the file of `grid.map` (with one task, so that small maps can be accepted).
fn through_config(data: &[u8]) {
    let dir = scratch_dir();
    let file = dir.join("fuzz.map");
    fs::write(&file, data).expect("write the scratch map");
    config::check_parse(
        "[grid]\nmap = \"fuzz.map\"\n[tasks]\ncount = 1\n",
        &dir,
        &[],
    );
    let _ = fs::remove_dir_all(&dir);
}

/// A directory of this process and thread for the scratch map (tests run in threads).
fn scratch_dir() -> PathBuf {
    let thread = format!("{:?}", std::thread::current().id());
    let thread: String = thread.chars().filter(char::is_ascii_digit).collect();
    let dir = std::env::temp_dir().join(format!("hgmp-fuzzcheck-{}-{thread}", std::process::id()));
    fs::create_dir_all(&dir).expect("create the scratch directory");
    dir
}
