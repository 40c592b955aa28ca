//! The check of a TOML tree against the documented keys: unknown keys (with a suggestion) and
//! values of the wrong type are reported with their full dotted name, and what passes is the
//! `Raw` values of the reader. Ranges are checked later, in `validate`.

use toml::{Table, Value};

use crate::error::{ConfigError, Origins};
use crate::keys::{self, Kind};
use crate::moved::{moved, moved_in};
use crate::raw::{Given, Raw};
use crate::suggest::suggest;

/// Check every key of `table` (recursively) against `keys()`; the values given, by key.
pub(crate) fn check(table: &Table, origins: &Origins) -> Result<Raw, ConfigError> {
    let mut raw = Raw::default();
    check_table(table, "", origins, &mut raw)?;
    Ok(raw)
}

fn check_table(
    table: &Table,
    prefix: &str,
    origins: &Origins,
    raw: &mut Raw,
) -> Result<(), ConfigError> {
    for (name, value) in table {
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        if name.contains('.') || name.is_empty() {
            // A quoted key such as `"grid.width" = 5` is one key named `grid.width`, not the
            // width in [grid]; serde would refuse it, so say so here with the key as written.
            if let Some(err) = moved(&key, Some(value), origins.of(&key)) {
                return Err(err);
            }
            let written = if prefix.is_empty() {
                format!("{name:?}")
            } else {
                format!("{prefix}.{name:?}")
            };
            return Err(ConfigError::UnknownKey {
                origin: origins.of(&key),
                key: written,
                suggestion: suggest(&key),
            });
        }
        if let Some(doc) = keys::find(&key) {
            if let (Kind::Integer, Value::String(text)) = (doc.kind, value)
                && is_integer_beyond_toml(text)
            {
                // `--set mission.seed=9223372036854775808`: an integer, too large for TOML.
                return Err(ConfigError::OutOfRange {
                    origin: origins.of(&key),
                    key,
                    value: text.trim().to_owned(),
                    allowed: doc.allowed.to_owned(),
                });
            }
            let Some(given) = typed(doc.kind, value) else {
                if let Some(err) = moved_in(&key, value, origins.of(&key)) {
                    return Err(err);
                }
                return Err(wrong_type(
                    origins,
                    &key,
                    value,
                    doc.kind.expected().to_owned(),
                ));
            };
            raw.insert(doc.name, given);
        } else if keys::is_section(&key) {
            match value {
                Value::Table(inner) => check_table(inner, &key, origins, raw)?,
                other => {
                    return Err(wrong_type(
                        origins,
                        &key,
                        other,
                        format!("a table (section [{key}])"),
                    ));
                }
            }
        } else {
            return Err(ConfigError::UnknownKey {
                origin: origins.of(&key),
                suggestion: suggest(&key),
                key,
            });
        }
    }
    Ok(())
}

/// An integer (digits, `_` between them, an optional sign) that TOML could not read because it
/// is outside `i64`: an override keeps such text as a string.
fn is_integer_beyond_toml(text: &str) -> bool {
    let t = text.trim();
    let digits = t.strip_prefix(['-', '+']).unwrap_or(t);
    !digits.is_empty()
        && digits.bytes().all(|b| b.is_ascii_digit() || b == b'_')
        && digits.bytes().any(|b| b.is_ascii_digit())
        && t.replace('_', "").parse::<i64>().is_err()
}

/// The value, if it is of the key's kind (an integer is a number too: `3` is `3.0`).
fn typed(kind: Kind, value: &Value) -> Option<Given> {
    Some(match (kind, value) {
        (Kind::Integer, Value::Integer(i)) => Given::Integer(*i),
        (Kind::Number, Value::Integer(i)) => Given::Number(*i as f64),
        (Kind::Number, Value::Float(x)) => Given::Number(*x),
        (Kind::Bool, Value::Boolean(b)) => Given::Bool(*b),
        (Kind::String, Value::String(s)) => Given::String(s.clone()),
        _ => return None,
    })
}

pub(crate) fn wrong_type(
    origins: &Origins,
    key: &str,
    value: &Value,
    expected: String,
) -> ConfigError {
    ConfigError::WrongType {
        origin: origins.of(key),
        key: key.to_owned(),
        value: show(value),
        expected,
        found: found(value),
    }
}

/// A TOML value as it would be written, shortened for compound values.
pub(crate) fn show(value: &Value) -> String {
    match value {
        Value::String(s) => show_str(s),
        Value::Integer(i) => i.to_string(),
        Value::Float(x) => show_f64(*x),
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(_) => "[...]".to_owned(),
        Value::Table(_) => "{...}".to_owned(),
    }
}

/// A string value, quoted and escaped, cut after 60 characters.
pub(crate) fn show_str(s: &str) -> String {
    const MAX: usize = 60;
    if s.chars().count() > MAX {
        let cut: String = s.chars().take(MAX).collect();
        format!("{cut:?}...")
    } else {
        format!("{s:?}")
    }
}

/// A float as TOML writes it (`nan`, `inf`, `0.5`, `140.0`).
pub(crate) fn show_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".to_owned()
        } else {
            "-inf".to_owned()
        }
    } else {
        format!("{x:?}")
    }
}

fn found(value: &Value) -> &'static str {
    match value {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}
