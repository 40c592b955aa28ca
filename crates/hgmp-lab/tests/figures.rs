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
    // All five whole: report.md, one table row per claim, every experiment's runs listed.
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert_eq!(Some(&report), results.report.as_ref());
    let rows: Vec<&str> = report.lines().filter(|l| l.starts_with("| E")).collect();
    for e in Experiment::ALL {
        let run = format!("| {} | `{}` | ", e.id(), e.name());
        assert!(
            rows.iter()
                .any(|r| r.starts_with(&run) && r.contains(" | 0..2 | ")),
            "no run row {run}"
        );
    }
    let claims = report.split("## Claims").nth(1).unwrap();
    let claims = claims.lines().filter(|l| l.starts_with("| E")).count();
    // E1: 2, E2: 3, E3 + E2/E3: 2, E4: 3, E5: 2 per baseline (two baselines).
    assert_eq!(claims, 14, "{report}");
    for r in &rows[Experiment::ALL.len()..] {
        let verdict = r.rsplit(" | ").next().unwrap();
        assert!(
            verdict.starts_with("yes")
                || verdict.starts_with("**no**")
                || verdict.starts_with("unknown"),
            "{r}"
        );
    }
}
