//! What the bad-input tests share: a scratch directory per test, the error a config text gives,
//! and the check that a message names what is wrong.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};

use hgmp_config::{ConfigError, parse};

/// A fresh directory for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("hgmp-config-bad-input")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

pub fn error_of(text: &str, base: &Path, overrides: &[&str]) -> ConfigError {
    let overrides: Vec<String> = overrides.iter().map(|s| (*s).to_owned()).collect();
    match parse(text, base, &overrides) {
        Ok(p) => panic!("expected an error for {text:?} {overrides:?}, got {p:?}"),
        Err(e) => e,
    }
}

pub fn check(label: &str, e: &ConfigError, needles: &[&str]) {
    let message = e.to_string();
    for needle in needles {
        assert!(
            message.contains(needle),
            "{label}: message\n  {message}\ndoes not contain\n  {needle}"
        );
    }
}

/// (label, config text, overrides, substrings of the message)
pub type Case = (
    &'static str,
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
);
