//! Typed reading of raw fields: apply the default, check the range or the allowed words, and
//! build an error that names the key, the value, its origin and what is allowed.

use std::ops::RangeInclusive;

use crate::error::{ConfigError, Origins};
use crate::schema::{show_f64, show_str};

/// The reader of one configuration's fields.
pub(crate) struct Fields<'a> {
    pub origins: &'a Origins,
}

/// How a default is shown in a message when the key was not given.
const DEFAULT: &str = "default";

impl Fields<'_> {
    /// An integer in `range` (`note` is appended to the range in messages), or the default.
    pub fn uint(
        &self,
        key: &str,
        value: Option<i64>,
        default: u32,
        range: RangeInclusive<u32>,
        note: &str,
    ) -> Result<u32, ConfigError> {
        self.uint_labelled(key, value, default, DEFAULT, range, note)
    }

    /// As `uint`, for a range that depends on `rule` (other keys): when one of those was set by an
    /// override and the value is refused, the message blames that override.
    pub fn uint_ruled(
        &self,
        key: &str,
        value: Option<i64>,
        default: u32,
        range: RangeInclusive<u32>,
        note: &str,
        rule: &[&str],
    ) -> Result<u32, ConfigError> {
        self.uint_labelled(key, value, default, DEFAULT, range, note)
            .map_err(|e| match e {
                ConfigError::OutOfRange {
                    key,
                    value,
                    allowed,
                    ..
                } => {
                    let mut keys = vec![key.as_str()];
                    keys.extend_from_slice(rule);
                    ConfigError::OutOfRange {
                        origin: self.origins.of_any(&keys),
                        key,
                        value,
                        allowed,
                    }
                }
                other => other,
            })
    }

    /// As `uint`, with `label` saying where the default comes from (`default: hunters + ...`).
    pub fn uint_labelled(
        &self,
        key: &str,
        value: Option<i64>,
        default: u32,
        label: &str,
        range: RangeInclusive<u32>,
        note: &str,
    ) -> Result<u32, ConfigError> {
        let (lo, hi) = (*range.start(), *range.end());
        let v = value.unwrap_or(i64::from(default));
        if let Ok(u) = u32::try_from(v)
            && range.contains(&u)
        {
            return Ok(u);
        }
        let shown = if value.is_some() {
            v.to_string()
        } else {
            format!("{v} ({label})")
        };
        Err(self.out_of_range(key, shown, format!("{lo}..={hi}{note}")))
    }

    /// A 64-bit integer in `range` (the `[runtime]` keys), or the default.
    pub fn uint64(
        &self,
        key: &str,
        value: Option<i64>,
        default: u64,
        range: RangeInclusive<u64>,
    ) -> Result<u64, ConfigError> {
        let (v, shown) = match value {
            Some(v) => (u64::try_from(v).ok(), v.to_string()),
            None => (Some(default), format!("{default} ({DEFAULT})")),
        };
        match v {
            Some(u) if range.contains(&u) => Ok(u),
            _ => Err(self.out_of_range(key, shown, format!("{}..={}", range.start(), range.end()))),
        }
    }

    /// A non-negative integer (`mission.seed`): TOML integers end at `i64::MAX`.
    pub fn seed(&self, key: &str, value: Option<i64>, default: u64) -> Result<u64, ConfigError> {
        match value {
            None => Ok(default),
            Some(v) => u64::try_from(v)
                .map_err(|_| self.out_of_range(key, v.to_string(), format!("0..={}", i64::MAX))),
        }
    }

    /// A finite number for which `ok` holds, or the default.
    pub fn number(
        &self,
        key: &str,
        value: Option<f64>,
        default: f64,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64, ConfigError> {
        let v = value.unwrap_or(default);
        let shown = || {
            if value.is_some() {
                show_f64(v)
            } else {
                format!("{} ({DEFAULT})", show_f64(v))
            }
        };
        if !v.is_finite() {
            return Err(ConfigError::NotFinite {
                origin: self.origins.of(key),
                key: key.to_owned(),
                value: shown(),
                allowed: allowed.to_owned(),
            });
        }
        if ok(v) {
            Ok(v)
        } else {
            Err(self.out_of_range(key, shown(), allowed.to_owned()))
        }
    }

    /// One of the words of `options`, or the default.
    pub fn choice<T: Copy>(
        &self,
        key: &str,
        value: Option<&str>,
        default: T,
        options: &[(&'static str, T)],
    ) -> Result<T, ConfigError> {
        let Some(word) = value else {
            return Ok(default);
        };
        options
            .iter()
            .find(|(name, _)| *name == word)
            .map(|(_, v)| *v)
            .ok_or_else(|| ConfigError::NotAllowed {
                origin: self.origins.of(key),
                key: key.to_owned(),
                value: show_str(word),
                allowed: allowed_words(options),
            })
    }

    pub fn out_of_range(&self, key: &str, value: String, allowed: String) -> ConfigError {
        ConfigError::OutOfRange {
            origin: self.origins.of(key),
            key: key.to_owned(),
            value,
            allowed,
        }
    }

    /// An error about keys that do not fit together; blames the first of them set by an override.
    pub fn conflict(&self, keys: &[&'static str], message: String) -> ConfigError {
        ConfigError::Conflict {
            origin: self.origins.of_any(keys),
            keys: keys.to_vec(),
            message,
        }
    }
}

/// `"second", "first"`: the allowed words as in `keys()`.
pub(crate) fn allowed_words<T>(options: &[(&'static str, T)]) -> String {
    let quoted: Vec<String> = options
        .iter()
        .map(|(name, _)| format!("\"{name}\""))
        .collect();
    quoted.join(", ")
}
