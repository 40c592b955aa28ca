//! The key table of `config/README.md`, written from `keys()`: the README holds it between two
//! marker lines, and a test (`tests/docs.rs`) checks that it is this text, or rewrites it.

use crate::keys::keys;

/// The line before the generated table in `config/README.md`.
pub const TABLE_START: &str =
    "<!-- key table: generated from crates/hgmp-config/src/table.rs; do not edit by hand -->";
/// The line after it.
pub const TABLE_END: &str = "<!-- end of the key table -->";

/// Every key as a Markdown table: key, default, allowed, meaning.
pub fn key_table() -> String {
    let mut out = String::from("| key | default | allowed | meaning |\n|---|---|---|---|\n");
    for k in keys() {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            k.name, k.default, k.allowed, k.meaning
        ));
    }
    out
}

/// `text` with the part between the marker lines replaced by `generated`; `None` if the markers
/// are missing.
pub fn replace_generated(text: &str, start: &str, end: &str, generated: &str) -> Option<String> {
    let (before, rest) = text.split_once(&format!("{start}\n"))?;
    let (_, after) = rest.split_once(&format!("{end}\n"))?;
    Some(format!("{before}{start}\n{generated}{end}\n{after}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generated_part_is_replaced_and_the_rest_kept() {
        let text = "intro\nSTART\nold\nrows\nEND\nrules\n";
        assert_eq!(
            replace_generated(text, "START", "END", "new\n").as_deref(),
            Some("intro\nSTART\nnew\nEND\nrules\n")
        );
        assert_eq!(replace_generated("no markers\n", "START", "END", ""), None);
        let table = key_table();
        assert!(table.contains("| `gatherer.queue` | 4 | 1..=10 with ordering"));
        // Table cells may not hold a pipe.
        assert!(
            table.lines().all(|l| l.matches('|').count() == 5),
            "{table}"
        );
    }
}
