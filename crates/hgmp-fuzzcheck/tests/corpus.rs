//! The fuzz targets' checks on stable, in the normal `cargo test`: every file of the committed
//! corpus `fuzz/corpus/<target>/` (seeds, minimized finds, fixed crashes) and of
//! `fuzz/artifacts/<target>/` (crashes of a local `scripts/fuzz` run, if any), then random
//! mutations of the corpus files.

use std::fs;
use std::panic::{self, AssertUnwindSafe};
use std::path::PathBuf;

use hgmp_fuzzcheck::{TARGETS, fuzz_dir, run};
use proptest::prelude::*;

fn files(target: &str, dir: &str) -> Vec<PathBuf> {
    let dir = fuzz_dir().join(dir).join(target);
    let Ok(entries) = fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("corpus entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

fn corpus(target: &str) -> Vec<Vec<u8>> {
    files(target, "corpus")
        .iter()
        .map(|p| fs::read(p).expect("read corpus file"))
        .collect()
}

#[test]
fn every_target_has_a_corpus() {
    for target in TARGETS {
        assert!(
            files(target, "corpus").len() >= 5,
            "fuzz/corpus/{target} has fewer than 5 files"
        );
    }
}

#[test]
fn the_corpus_and_artifacts_pass_the_checks() {
    let mut failures = Vec::new();
    let mut count = 0;
    for target in TARGETS {
        for dir in ["corpus", "artifacts"] {
            for path in files(target, dir) {
                let data = fs::read(&path).expect("read");
                count += 1;
                if let Err(e) = panic::catch_unwind(AssertUnwindSafe(|| run(target, &data))) {
                    let why = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                        .unwrap_or_default();
                    failures.push(format!("{target}: {}: {why}", path.display()));
                }
            }
        }
    }
    assert!(count > 0);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// One edit of a byte string.
#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
    /// Copy `len` bytes from `from` to `to` (within the input).
    Splice(usize, usize, usize),
    /// One of the characters parsers care about.
    Special(usize, usize),
}

const SPECIAL: &[&[u8]] = &[
    b"\n",
    b"\r\n",
    b"=",
    b"\"",
    b"[",
    b"]",
    b".",
    b"-",
    b"0",
    b"4096",
    b"4097",
    b"nan",
    b"@",
    b" ",
    b"\xff",
    b"\xef\xbb\xbf",
    b"\0",
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), any::<usize>(), 1..16usize).prop_map(|(a, b, n)| Edit::Splice(a, b, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, s)| Edit::Special(i, s)),
    ]
}

fn apply(data: &mut Vec<u8>, e: &Edit) {
    let at = |i: usize, len: usize| if len == 0 { 0 } else { i % len };
    let len = data.len();
    match *e {
        Edit::Flip(i, b) if len > 0 => data[at(i, len)] ^= b,
        Edit::Insert(i, b) => data.insert(at(i, len + 1), b),
        Edit::Delete(i) if len > 0 => {
            data.remove(at(i, len));
        }
        Edit::Truncate(i) => data.truncate(at(i, len + 1)),
        Edit::Splice(from, to, n) if len > 0 => {
            let from = at(from, len);
            let chunk: Vec<u8> = data[from..(from + n).min(len)].to_vec();
            let to = at(to, len + 1);
            data.splice(to..to, chunk);
        }
        Edit::Special(i, s) => {
            let to = at(i, len + 1);
            data.splice(to..to, SPECIAL[s % SPECIAL.len()].iter().copied());
        }
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_seeds_pass_the_checks(
        target in 0..TARGETS.len(),
        seed in any::<usize>(),
        edits in prop::collection::vec(edit(), 1..8),
    ) {
        let target = TARGETS[target];
        let seeds = corpus(target);
        let mut data = seeds[seed % seeds.len()].clone();
        for e in &edits {
            apply(&mut data, e);
        }
        run(target, &data);
    }
}
