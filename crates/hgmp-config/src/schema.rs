//! The check of a TOML tree against the documented keys, before deserialization: unknown keys
//! (with a suggestion) and values of the wrong type are reported with their full dotted name,
//! which serde's own errors cannot do well. Ranges are checked later, in `validate`.

use toml::{Table, Value};

use crate::error::{ConfigError, Origins};
use crate::keys::{self, Kind};
use crate::suggest::suggest;

/// Check every key of `table` (recursively) against `keys()`.
pub(crate) fn check(table: &Table, origins: &Origins) -> Result<(), ConfigError> {
    check_table(table, "", origins)
}

fn check_table(table: &Table, prefix: &str, origins: &Origins) -> Result<(), ConfigError> {
    for (name, value) in table {
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        if name.contains('.') || name.is_empty() {
            // A quoted key such as `"grid.width" = 5` is one key named `grid.width`, not the
            // width in [grid]; serde would refuse it, so say so here with the key as written.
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
            if !fits(doc.kind, value) {
                return Err(wrong_type(
                    origins,
                    &key,
                    value,
                    doc.kind.expected().to_owned(),
                ));
            }
        } else if keys::is_section(&key) {
            match value {
                Value::Table(inner) => check_table(inner, &key, origins)?,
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

fn fits(kind: Kind, value: &Value) -> bool {
    matches!(
        (kind, value),
        (Kind::Integer, Value::Integer(_))
            | (Kind::Number, Value::Integer(_) | Value::Float(_))
            | (Kind::Bool, Value::Boolean(_))
            | (Kind::String, Value::String(_))
    )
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
