//! Names users type that are not keys but stand for one: `scheme.allocator`, the issue's name for
//! what is the top-level key `allocator` (`scheme` is a string key, so it cannot hold a table).
//! Such a name gets an error that names the real key instead of a bare "unknown key".

use toml::Value;

use crate::error::{ConfigError, Origin};
use crate::schema::show;

/// (the name typed, the key it stands for, why it is not that name).
const MOVED: &[(&str, &str, &str)] = &[(
    "scheme.allocator",
    "allocator",
    "`scheme` is the scheme's name (a string) and the allocator is a top-level key of its own",
)];

/// The error for `name` (a full dotted name) if it is one of the names that stand for a key.
pub(crate) fn moved(name: &str, value: Option<&Value>, origin: Origin) -> Option<ConfigError> {
    let &(_, key, why) = MOVED.iter().find(|(typed, ..)| *typed == name)?;
    let example = value.map_or_else(|| "...".to_owned(), show);
    Some(ConfigError::Moved {
        origin,
        name: name.to_owned(),
        key,
        example,
        why,
    })
}

/// The error for a table given to the string key `key` that holds a moved name
/// (`[scheme]` with `allocator = "cbba"`).
pub(crate) fn moved_in(key: &str, value: &Value, origin: Origin) -> Option<ConfigError> {
    let Value::Table(table) = value else {
        return None;
    };
    table
        .iter()
        .find_map(|(name, inner)| moved(&format!("{key}.{name}"), Some(inner), origin.clone()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheme_allocator_names_allocator() {
        let value = Value::String("cbba".into());
        let err = moved("scheme.allocator", Some(&value), Origin::Text).unwrap();
        let text = err.to_string();
        assert!(text.contains("`scheme.allocator` is not a key"), "{text}");
        assert!(text.contains(r#"allocator = "cbba""#), "{text}");
        assert!(moved("scheme.other", None, Origin::Text).is_none());
    }
}
