//! The generated part of docs/recording.md, the list of recorded parameters, is what
//! `hgmp_record::params::params_layout()` writes. `HGMP_WRITE_DOCS=1 cargo test -p hgmp-record
//! --test docs` rewrites it after a key was added to `crates/hgmp-config/src/table.rs`.

use std::path::Path;

use hgmp_config::docs::replace_generated;
use hgmp_record::params::{LAYOUT_END, LAYOUT_START, params_layout};

#[test]
fn the_recorded_parameters_in_the_docs_are_generated_from_the_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/recording.md");
    let text = std::fs::read_to_string(&path).expect("docs/recording.md");
    let want = replace_generated(&text, LAYOUT_START, LAYOUT_END, &params_layout())
        .expect("docs/recording.md has the recorded parameters' marker lines");
    if std::env::var_os("HGMP_WRITE_DOCS").is_some() {
        std::fs::write(&path, &want).expect("writing docs/recording.md");
        return;
    }
    assert!(
        text == want,
        "docs/recording.md's recorded parameters are not what the table makes; rewrite them \
         with `HGMP_WRITE_DOCS=1 cargo test -p hgmp-record --test docs`. They should be:\n{}",
        params_layout()
    );
}
