//! The errors of loading a configuration, and where the offending value came from.
//! Every message names the file or override, the key, the value and what is allowed.

use std::collections::BTreeMap;
use std::fmt;
use std::io;
use std::path::PathBuf;

use hgmp_model::map::MapError;
use thiserror::Error;

/// Where a value came from: the config file, a `KEY=VALUE` override, or text without a name.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Origin {
    /// The config file at this path (as given to `load`).
    File(PathBuf),
    /// The override with this text.
    Override(String),
    /// Text passed to `parse`, which has no file name.
    Text,
}

impl fmt::Display for Origin {
    /// The prefix of an error message: `config/x.toml: `, ``override `k=v`: `` or nothing.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::File(path) => write!(f, "{}: ", path.display()),
            Origin::Override(text) => write!(f, "override `{text}`: "),
            Origin::Text => Ok(()),
        }
    }
}

/// Why a configuration was refused.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The config file could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Read { path: PathBuf, error: io::Error },

    /// The TOML does not parse; the message is toml's, with line and column.
    #[error("{origin}{message}")]
    Syntax { origin: Origin, message: String },

    /// An override is not of the form `KEY=VALUE`.
    #[error("override `{text}` is malformed: {reason}")]
    MalformedOverride { text: String, reason: &'static str },

    /// A key (or section) that does not exist.
    #[error("{origin}unknown key `{key}`{}", Suggestion(suggestion))]
    UnknownKey {
        origin: Origin,
        key: String,
        suggestion: Option<&'static str>,
    },

    /// A name that is not a key but stands for one (`scheme.allocator` for `allocator`).
    #[error("{origin}`{name}` is not a key: use the key `{key}` ({key} = {example}); {why}")]
    Moved {
        origin: Origin,
        name: String,
        key: &'static str,
        /// The value given, as TOML text, for the example.
        example: String,
        why: &'static str,
    },

    /// A value of the wrong TOML type.
    #[error("{origin}`{key}` = {value} has the wrong type (expected {expected}, found {found})")]
    WrongType {
        origin: Origin,
        key: String,
        value: String,
        expected: String,
        found: &'static str,
    },

    /// A number outside its range.
    #[error("{origin}`{key}` = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        origin: Origin,
        key: String,
        value: String,
        allowed: String,
    },

    /// A NaN or infinite number.
    #[error("{origin}`{key}` = {value} is not a finite number (allowed: {allowed})")]
    NotFinite {
        origin: Origin,
        key: String,
        value: String,
        allowed: String,
    },

    /// A value that is not one of the allowed words (or numbers).
    #[error("{origin}`{key}` = {value} is not allowed (allowed: {allowed})")]
    NotAllowed {
        origin: Origin,
        key: String,
        value: String,
        allowed: String,
    },

    /// Keys whose values do not fit together.
    #[error("{origin}{message}")]
    Conflict {
        origin: Origin,
        keys: Vec<&'static str>,
        message: String,
    },

    /// A `[[faults]]` entry, `--fault` text or `[restart]` setting that is not valid.
    #[error("{origin}{entry}: {reason}")]
    Fault {
        origin: Origin,
        /// `faults[1]`, `restart.agents[0]`, `--fault "..."`.
        entry: String,
        reason: String,
    },

    /// The map file of `grid.map` could not be read.
    #[error("{origin}`grid.map` = {value}: cannot read {}: {error}", path.display())]
    MapRead {
        origin: Origin,
        value: String,
        path: PathBuf,
        error: io::Error,
    },

    /// The map file of `grid.map` is not a valid MovingAI map.
    #[error("{origin}`grid.map` = {value}: {} {error}", path.display())]
    Map {
        origin: Origin,
        value: String,
        path: PathBuf,
        error: MapError,
    },
}

struct Suggestion<'a>(&'a Option<&'static str>);

impl fmt::Display for Suggestion<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(s) => write!(f, " (did you mean `{s}`?)"),
            None => Ok(()),
        }
    }
}

/// Which origin each key's value has: the file's, unless an override set it.
#[derive(Clone, Debug)]
pub(crate) struct Origins {
    file: Origin,
    overridden: BTreeMap<String, String>,
}

impl Origins {
    pub(crate) fn new(file: Origin) -> Self {
        Origins {
            file,
            overridden: BTreeMap::new(),
        }
    }

    pub(crate) fn file(&self) -> Origin {
        self.file.clone()
    }

    pub(crate) fn set_by_override(&mut self, key: &str, text: &str) {
        self.overridden.insert(key.to_owned(), text.to_owned());
    }

    /// The origin of `key`'s value.
    pub(crate) fn of(&self, key: &str) -> Origin {
        if let Some(text) = self.overridden.get(key) {
            return Origin::Override(text.clone());
        }
        self.file.clone()
    }

    /// The origin of the first of `keys` set by an override, else the file's.
    pub(crate) fn of_any(&self, keys: &[&str]) -> Origin {
        keys.iter()
            .find_map(|k| self.overridden.get(*k).map(|t| Origin::Override(t.clone())))
            .unwrap_or_else(|| self.file.clone())
    }
}
