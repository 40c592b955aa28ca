//! The documentation of every configuration key: name, kind, default, allowed values, meaning,
//! made from the table (`table.rs`). It is also the schema the TOML tree is checked against, so
//! a key that is not listed cannot be set; `config/README.md`'s key table is generated from it.

use std::sync::LazyLock;

use crate::Mission;
use crate::table::KEYS;

/// The TOML type a key takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Kind {
    /// A TOML integer.
    Integer,
    /// A TOML float or integer.
    Number,
    /// `true` or `false`.
    Bool,
    /// A TOML string (a choice among words, or a path).
    String,
}

impl Kind {
    /// What a value of this kind looks like, for error messages.
    pub fn expected(self) -> &'static str {
        match self {
            Kind::Integer => "an integer",
            Kind::Number => "a number",
            Kind::Bool => "true or false",
            Kind::String => "a string",
        }
    }
}

/// One configuration key, as documented in `config/README.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct KeyDoc {
    /// Dotted name, e.g. `gatherer.queue`.
    pub name: &'static str,
    pub kind: Kind,
    /// The default, as TOML text where it is a value (`none` and formulas otherwise).
    pub default: &'static str,
    /// The values accepted, as text.
    pub allowed: &'static str,
    /// One line on what the key does.
    pub meaning: &'static str,
}

/// The default and allowed texts of every key, made once from the table.
static TEXTS: LazyLock<Vec<(String, String)>> = LazyLock::new(|| {
    let defaults = Mission::defaults();
    KEYS.iter()
        .map(|k| (k.default_text(&defaults), k.allowed_text()))
        .collect()
});

static DOCS: LazyLock<Vec<KeyDoc>> = LazyLock::new(|| {
    KEYS.iter()
        .zip(TEXTS.iter())
        .map(|(k, (default, allowed))| KeyDoc {
            name: k.name(),
            kind: k.kind(),
            default,
            allowed,
            meaning: k.meaning(),
        })
        .collect()
});

/// Every configuration key with its documentation, in the order of `config/paper.toml`.
pub fn keys() -> &'static [KeyDoc] {
    &DOCS
}

/// The documentation of one key.
pub(crate) fn find(name: &str) -> Option<&'static KeyDoc> {
    keys().iter().find(|k| k.name == name)
}

/// True when `name` is a section (`grid`, `agents.speed`) rather than a key.
pub(crate) fn is_section(name: &str) -> bool {
    first_in(name).is_some()
}

/// The first key of `section`.
pub(crate) fn first_in(section: &str) -> Option<&'static str> {
    keys().iter().map(|k| k.name).find(|n| {
        n.strip_prefix(section)
            .is_some_and(|rest| rest.starts_with('.'))
    })
}

/// Every section name, in order of first appearance.
pub(crate) fn sections() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for k in keys() {
        for (i, c) in k.name.char_indices() {
            if c == '.' && !out.contains(&&k.name[..i]) {
                out.push(&k.name[..i]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_dotted_lowercase() {
        let all = keys();
        for (i, k) in all.iter().enumerate() {
            assert!(
                all[..i].iter().all(|o| o.name != k.name),
                "duplicate {}",
                k.name
            );
            assert!(
                k.name
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b == b'.' || b == b'_'),
                "{}",
                k.name
            );
            assert!(!k.meaning.is_empty() && !k.allowed.is_empty() && !k.default.is_empty());
            // Table cells of config/README.md may not hold a pipe.
            assert!(
                ![k.default, k.allowed, k.meaning]
                    .iter()
                    .any(|t| t.contains('|')),
                "{}",
                k.name
            );
        }
    }

    #[test]
    fn sections_and_keys() {
        assert!(is_section("grid"));
        assert!(is_section("agents.speed"));
        assert!(!is_section("grid.width"));
        assert!(!is_section("gri"));
        assert!(!is_section("scheme"));
        assert!(find("gatherer.queue").is_some());
        assert_eq!(
            sections(),
            [
                "grid",
                "agents",
                "agents.speed",
                "tasks",
                "mission",
                "reward",
                "hunter",
                "gatherer",
                "cost",
                "map",
                "auction",
                "bargain",
                "board",
                "metrics",
                "comms",
                "runtime"
            ]
        );
    }
}
