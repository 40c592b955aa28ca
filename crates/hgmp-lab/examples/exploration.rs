//! The table of EXPERIMENTS.md's "Reference mode: how the hunters explore": for a config (the
//! reference one), the authors' hunter knobs all at their defaults (the mission as it was before
//! them), each alone on top of that, and all as the config gives them; seeds 0..N-1, in-process.
//! With `--before DIR`, first a row of the recordings (`*.hgr`) in DIR, written by another build
//! (`hgmp run --record`): the same figures from the tiles their frames hold.
//!
//! `cargo run --release -p hgmp-lab --example exploration -- CONFIG [--seeds N] [--before DIR]`

use hgmp_lab::exploration::{self, Figures, Spread};
use hgmp_record::Recording;
use hgmp_record::format::RoleRec;
use std::path::{Path, PathBuf};

/// The knobs, each at its default and at the authors' value.
const KNOBS: [(&str, &str, &str); 5] = [
    ("hunter.frontier_search", "path", "rings"),
    ("hunter.frontier_kind", "edge", "rim"),
    ("hunter.patience_scope", "task", "hunter"),
    ("board.after_failure", "announce", "hide"),
    ("metrics.authors_count", "gathered", "agreements"),
];

fn fail(what: impl std::fmt::Display) -> ! {
    eprintln!("exploration: {what}");
    std::process::exit(2);
}

/// The recordings of DIR, as figures.
fn before(dir: &Path) -> Figures {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| fail(format!("{}: {e}", dir.display())))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "hgr"))
        .collect();
    files.sort();
    let mut f = Figures::default();
    for path in files {
        let rec = Recording::read_file(&path).unwrap_or_else(|e| fail(e));
        let grid = hgmp_model::world::build_grid(&rec.params).unwrap_or_else(|e| fail(e));
        let hunters: Vec<usize> = (rec.header.agents.iter().enumerate())
            .filter(|(_, a)| a.role == RoleRec::Hunter)
            .map(|(i, _)| i)
            .collect();
        let mut spread = Spread::default();
        let mut tiles = Vec::new();
        for frame in &rec.frames {
            tiles.clear();
            tiles.extend(hunters.iter().map(|&i| frame.agents[i].tile));
            spread.add(&grid, &tiles);
        }
        let end = rec
            .end
            .unwrap_or_else(|| fail(format!("{}: no end", path.display())));
        let report = hgmp_engine::output::from_json(&end.report_json).unwrap_or_else(|e| fail(e));
        f.add(&report, &spread);
    }
    f
}

/// Seeds 0..seeds of `config` with `overrides`.
fn run(config: &Path, overrides: &[String], seeds: u64) -> Figures {
    let mut f = Figures::default();
    for seed in 0..seeds {
        let mut o = overrides.to_vec();
        o.push(format!("mission.seed={seed}"));
        let p = hgmp_config::load(config, &o).unwrap_or_else(|e| fail(e));
        let (report, spread) = exploration::run(&p).unwrap_or_else(|e| fail(e));
        f.add(&report, &spread);
    }
    f
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = None;
    let (mut seeds, mut dir) = (40u64, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seeds" => {
                let n = it.next().and_then(|n| n.parse().ok());
                seeds = n.unwrap_or_else(|| fail("--seeds takes a number"));
            }
            "--before" => dir = it.next().map(PathBuf::from),
            _ => config = Some(PathBuf::from(a)),
        }
    }
    let config =
        config.unwrap_or_else(|| fail("usage: exploration CONFIG [--seeds N] [--before DIR]"));
    println!(
        "| reading | missions | tasks gathered | agreements | hunters' mean pairwise distance | \
         gatherers' tiles per gathered task | authors' score |"
    );
    println!("|---|---|---|---|---|---|---|");
    if let Some(dir) = dir {
        println!(
            "{}",
            before(&dir).row("before: recordings of the build before the knobs")
        );
    }
    let defaults: Vec<String> = KNOBS.iter().map(|(k, d, _)| format!("{k}={d}")).collect();
    println!(
        "{}",
        run(&config, &defaults, seeds).row("the knobs at their defaults")
    );
    for (i, (k, _, v)) in KNOBS.iter().enumerate() {
        let mut o = defaults.clone();
        o[i] = format!("{k}={v}");
        println!(
            "{}",
            run(&config, &o, seeds).row(&format!("`{k} = \"{v}\"` alone"))
        );
    }
    println!(
        "{}",
        run(&config, &[], seeds).row("all five (the config as given)")
    );
}
