//! The first stage of a configuration: the values given for the documented keys, each of the
//! key's TOML type (the schema check made sure) and nothing checked further. Integers stay `i64`
//! (what TOML holds) so that a negative or huge value reaches the reader and is reported as out
//! of range; choices stay words, mapped to the model's enums by their codecs.

use std::collections::BTreeMap;

/// A value given for a key, of the key's kind.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Given {
    Integer(i64),
    /// A float, or an integer given for a number key (`3` is `3.0`).
    Number(f64),
    Bool(bool),
    String(String),
}

/// Every value given for a documented key, by dotted name.
#[derive(Debug, Default)]
pub(crate) struct Raw {
    values: BTreeMap<&'static str, Given>,
}

impl Raw {
    pub fn insert(&mut self, key: &'static str, value: Given) {
        self.values.insert(key, value);
    }

    pub fn get(&self, key: &str) -> Option<&Given> {
        debug_assert!(crate::keys::find(key).is_some(), "`{key}` is not a key");
        self.values.get(key)
    }

    /// The integer given for `key` (an integer key).
    pub fn int(&self, key: &str) -> Option<i64> {
        match self.get(key) {
            Some(Given::Integer(i)) => Some(*i),
            _ => None,
        }
    }

    /// The number given for `key` (a number key).
    pub fn number(&self, key: &str) -> Option<f64> {
        match self.get(key) {
            Some(Given::Number(x)) => Some(*x),
            _ => None,
        }
    }

    /// The string given for `key` (a string key).
    pub fn text(&self, key: &str) -> Option<&str> {
        match self.get(key) {
            Some(Given::String(s)) => Some(s),
            _ => None,
        }
    }
}
