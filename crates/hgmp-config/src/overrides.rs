//! `KEY=VALUE` overrides (`--set gatherer.queue=10`), applied to the parsed TOML tree before it is
//! checked and deserialized, so an override is validated exactly like the same key in the file.
//! The value is read as a TOML value; text that is not one (`first`, `maps/a.map`) is a string.

use std::str::FromStr;

use toml::{Table, Value};

use crate::error::{ConfigError, Origin, Origins};
use crate::keys;
use crate::moved::moved;
use crate::schema::wrong_type;
use crate::suggest::suggest;

/// Apply `overrides` in order (a later one wins) to `table`, recording their origins.
pub(crate) fn apply(
    table: &mut Table,
    overrides: &[String],
    origins: &mut Origins,
) -> Result<(), ConfigError> {
    for text in overrides {
        let (key, value) = split(text)?;
        if keys::find(key).is_none() {
            let origin = Origin::Override(text.clone());
            if let Some(err) = moved(key, Some(&parse_value(value)), origin) {
                return Err(err);
            }
            // A section (`grid=5`) is not settable as a whole: point at its first key.
            let suggestion = if keys::is_section(key) {
                keys::first_in(key)
            } else {
                suggest(key)
            };
            return Err(ConfigError::UnknownKey {
                origin: Origin::Override(text.clone()),
                key: key.to_owned(),
                suggestion,
            });
        }
        set(table, key, parse_value(value), origins)?;
        origins.set_by_override(key, text);
    }
    Ok(())
}

/// `KEY=VALUE` -> (`KEY`, `VALUE`), both trimmed; the value may contain `=`.
fn split(text: &str) -> Result<(&str, &str), ConfigError> {
    let malformed = |reason| ConfigError::MalformedOverride {
        text: text.to_owned(),
        reason,
    };
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| malformed("expected KEY=VALUE, e.g. gatherer.queue=10"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(malformed("the key before `=` is empty"));
    }
    Ok((key, value.trim()))
}

/// A TOML value (`10`, `0.4`, `false`, `"x"`), or the text itself as a string.
pub(crate) fn parse_value(text: &str) -> Value {
    Value::from_str(text).unwrap_or_else(|_| Value::String(text.to_owned()))
}

/// Set the dotted `key` in `table`, creating sections as needed.
fn set(table: &mut Table, key: &str, value: Value, origins: &Origins) -> Result<(), ConfigError> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let leaf = parts.pop().unwrap_or(key);
    let mut current = table;
    let mut path = String::new();
    for part in parts {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(part);
        let entry = current
            .entry(part.to_owned())
            .or_insert_with(|| Value::Table(Table::new()));
        current = match entry {
            Value::Table(inner) => inner,
            other => {
                let expected = format!("a table (section [{path}])");
                return Err(wrong_type(origins, &path, other, expected));
            }
        };
    }
    current.insert(leaf.to_owned(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_as_toml_or_fall_back_to_strings() {
        assert_eq!(parse_value("10"), Value::Integer(10));
        assert_eq!(parse_value("1_000"), Value::Integer(1000));
        assert_eq!(parse_value("0.4"), Value::Float(0.4));
        assert_eq!(parse_value("false"), Value::Boolean(false));
        assert_eq!(parse_value("\"second\""), Value::String("second".into()));
        assert_eq!(parse_value("first"), Value::String("first".into()));
        assert_eq!(
            parse_value("maps/rooms.map"),
            Value::String("maps/rooms.map".into())
        );
        assert_eq!(parse_value(""), Value::String(String::new()));
        assert_eq!(parse_value("1 2"), Value::String("1 2".into()));
        assert_eq!(parse_value("1\nx = 2"), Value::String("1\nx = 2".into()));
        assert!(matches!(parse_value("nan"), Value::Float(x) if x.is_nan()));
    }

    #[test]
    fn split_trims_and_keeps_later_equals() {
        assert_eq!(
            split(" gatherer.queue = 10 ").unwrap(),
            ("gatherer.queue", "10")
        );
        assert_eq!(split("grid.map=a=b.map").unwrap(), ("grid.map", "a=b.map"));
        assert!(split("gatherer.queue").is_err());
        assert!(split("=3").is_err());
    }
}
