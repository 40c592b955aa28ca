//! The missions' outcomes, pinned: a digest of the report and of every tick's world digest of a
//! few configurations and seeds, in-process, against `tests/pinned/digests.txt`. The
//! equivalence tests compare the two transports with each other, so a change of the model's
//! behaviour passes them; this test does not. `HGMP_PIN_UPDATE=1` rewrites the file, for a
//! change that is meant, committed with the file and the reason in its message.

use hgmp_engine::mission::{digest_line, run_inproc_observed};
use hgmp_model::wire::fnv1a;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Name, config file, overrides: the paper's mission, the reference config, obstacles, the
/// single-type baseline and an imperfect network.
const CASES: [(&str, &str, &[&str]); 5] = [
    ("paper", "paper.toml", &[]),
    ("reference", "reference.toml", &[]),
    ("obstacles", "obstacles.toml", &[]),
    ("single-type", "single-type.toml", &[]),
    (
        "latency-2-loss",
        "paper.toml",
        &["comms.latency_to_hunter=2", "comms.loss=0.1"],
    ),
];
const SEEDS: [u64; 3] = [0, 1, 2];

fn pins_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/pinned/digests.txt")
}

/// One line of the file: `NAME seed=S ticks=T gathered=G report=HEX digests=HEX`, the digests
/// the FNV-1a of the report's JSON and of the tick lines as `scripts/digests` prints them.
fn pin(name: &str, config: &str, overrides: &[&str], seed: u64) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config")
        .join(config);
    let mut o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    o.push(format!("mission.seed={seed}"));
    let p = hgmp_config::load(&path, &o).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut ticks = String::new();
    let report = run_inproc_observed(&p, |w| ticks.push_str(&digest_line(w)))
        .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
    let json = serde_json::to_string(&report).expect("a report serialises");
    format!(
        "{name} seed={seed} ticks={} gathered={} report={:016x} digests={:016x}",
        ticks.lines().count(),
        report.mission.gathered,
        fnv1a(json.as_bytes()),
        fnv1a(ticks.as_bytes()),
    )
}

/// Lines by their mission (name and seed).
fn by_mission(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let key = l.split(' ').take(2).collect::<Vec<_>>().join(" ");
            (key, l.to_string())
        })
        .collect()
}

#[test]
fn the_pinned_missions_are_unchanged() {
    let now: Vec<String> = CASES
        .iter()
        .flat_map(|&(name, config, o)| SEEDS.map(|s| pin(name, config, o, s)))
        .collect();
    let file = pins_file();
    if std::env::var("HGMP_PIN_UPDATE").is_ok_and(|v| v == "1") {
        let head = "# Written by `HGMP_PIN_UPDATE=1 cargo test -p hgmp-lab --test pinned`; \
                    see tests/pinned.rs.\n";
        std::fs::write(&file, format!("{head}{}\n", now.join("\n"))).expect("the pins written");
        eprintln!("rewrote {}", file.display());
        return;
    }
    let text = std::fs::read_to_string(&file)
        .unwrap_or_else(|e| panic!("{}: {e} (HGMP_PIN_UPDATE=1 writes it)", file.display()));
    let (want, got) = (by_mission(&text), by_mission(&now.join("\n")));
    let mut diff = Vec::new();
    for key in want
        .keys()
        .chain(got.keys().filter(|k| !want.contains_key(*k)))
    {
        let (w, g) = (want.get(key), got.get(key));
        if w != g {
            let show = |l: Option<&String>| l.map_or("(none)".to_string(), String::clone);
            diff.push(format!("  pinned: {}\n  now:    {}", show(w), show(g)));
        }
    }
    assert!(
        diff.is_empty(),
        "{} of {} missions differ from their pins:\n{}\n\nEither the change is a bug, or it changes the \
         model's behaviour on purpose: then rewrite the pins with `HGMP_PIN_UPDATE=1 cargo test \
         -p hgmp-lab --test pinned` and commit crates/hgmp-lab/tests/pinned/digests.txt in the \
         same commit, saying in its message why the missions changed.",
        diff.len(),
        got.len(),
        diff.join("\n"),
    );
}
