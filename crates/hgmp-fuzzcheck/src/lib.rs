//! The checks behind the fuzz targets of `fuzz/` (cargo-fuzz), in a crate of the workspace so that
//! the stable `cargo test` replays the fuzz corpus through exactly the same code
//! (`tests/corpus.rs`). Each check takes arbitrary bytes, runs them through a parser of HGMP, and
//! panics (which the fuzzer reports as a crash) if the parser panics, or if it refuses the input
//! with a message that does not name what is wrong, or if it accepts something it should not.
//!
//! | target | input | parser |
//! |---|---|---|
//! | `config_toml` | the text of a config file | `hgmp_config::parse_mission`, then the world's grid |
//! | `config_override` | `KEY=VALUE` lines, one override each, on `config/paper.toml` | the `--set` path |
//! | `map_file` | the bytes of a `.map` file | `parse_movingai`, the grid, and `grid.map` in a config |
//! | `proto_decode` | wire messages built field by field | `hgmp_proto::convert` |
#![forbid(unsafe_code)]

pub mod config;
pub mod map;
pub mod proto;

use std::path::{Path, PathBuf};

/// The fuzz targets, by name (the names of `fuzz/fuzz_targets/*.rs` and `fuzz/corpus/*`).
pub const TARGETS: &[&str] = &["config_toml", "config_override", "map_file", "proto_decode"];

/// Run the check of `target` on `data`. Panics on a finding, and on an unknown target.
pub fn run(target: &str, data: &[u8]) {
    match target {
        "config_toml" => config::config_toml(data),
        "config_override" => config::config_override(data),
        "map_file" => map::map_file(data),
        "proto_decode" => proto::proto_decode(data),
        other => panic!("unknown fuzz target `{other}` (known: {TARGETS:?})"),
    }
}

/// The repository's `config/` directory: the base of relative `grid.map` paths in the checks,
/// so that `maps/rooms.map` in a fuzzed config is the real map.
pub fn config_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config"))
}

/// The repository's `fuzz/` directory (corpora and artifacts).
pub fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}
