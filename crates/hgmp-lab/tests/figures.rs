//! The figures: a tiny run of every experiment writes each expected PNG and SVG, non-empty,
//! the PNG of the documented size.

use std::path::PathBuf;

use hgmp_lab::figures::{SIZE, names};
use hgmp_lab::{Experiment, Options, SeedRange};

/// Missions of 10 ticks on a 12x12 grid, 2 seeds: the sweeps' 441 cells stay cheap.
fn tiny() -> Options {
    let mut o = Options::new(Some(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/paper.toml"
    ))));
    o.overrides = [
        "grid.width=12",
        "grid.height=12",
        "tasks.count=4",
        "mission.iterations=10",
    ]
    .map(String::from)
    .to_vec();
    o.seeds = SeedRange::first(2).unwrap();
    o.cell_seeds = SeedRange::first(2).unwrap();
    o
}

#[test]
fn every_figure_is_written_as_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let results = hgmp_lab::run(&Experiment::ALL, &tiny(), 2, &|_| {}).unwrap();
    hgmp_lab::write(dir.path(), &results).unwrap();
    let all: Vec<&str> = Experiment::ALL
        .iter()
        .flat_map(|&e| names(e))
        .copied()
        .collect();
    assert_eq!(all.len(), 7);
    for name in all {
        let png = std::fs::read(dir.path().join(format!("{name}.png"))).unwrap();
        assert!(png.len() > 24, "{name}.png is too short");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((w, h), SIZE, "{name}.png");
        let svg = std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{name}.svg");
        assert!(svg.contains("Fig. "), "{name}.svg has no title");
    }
}
