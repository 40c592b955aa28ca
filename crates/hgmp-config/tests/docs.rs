//! The generated part of `config/README.md`, its key table, is what `hgmp_config::key_table()`
//! writes. `HGMP_WRITE_DOCS=1 cargo test -p hgmp-config --test docs` rewrites it after a key
//! was added or changed in `crates/hgmp-config/src/table.rs`.

use std::path::Path;

use hgmp_config::docs::{TABLE_END, TABLE_START, key_table, replace_generated};

#[test]
fn the_readme_key_table_is_generated_from_the_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/README.md");
    let text = std::fs::read_to_string(&path).expect("config/README.md");
    let want = replace_generated(&text, TABLE_START, TABLE_END, &key_table())
        .expect("config/README.md has the key table's marker lines");
    if std::env::var_os("HGMP_WRITE_DOCS").is_some() {
        std::fs::write(&path, &want).expect("writing config/README.md");
        return;
    }
    assert!(
        text == want,
        "config/README.md's key table is not the one the table makes; rewrite it with \
         `HGMP_WRITE_DOCS=1 cargo test -p hgmp-config --test docs`. It should be:\n{}",
        key_table()
    );
}
