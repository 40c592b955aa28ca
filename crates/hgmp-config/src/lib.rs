//! Mission configuration: a TOML file plus `KEY=VALUE` overrides, turned into the validated
//! `hgmp_model::params::Params`, with an error that names the file, key, value and what is allowed.
//! It does not run anything and holds no defaults of its own: missing keys take the paper's values
//! (`Params::paper()`); `keys()` documents every key for `config/README.md` and `--keys`.
#![forbid(unsafe_code)]

mod error;
mod fields;
mod grid;
mod keys;
mod overrides;
mod raw;
mod schema;
mod suggest;
mod validate;

use std::fs;
use std::path::Path;

use hgmp_model::params::Params;
use toml::Table;

pub use error::{ConfigError, Origin};
pub use keys::{KeyDoc, Kind, keys};

use error::Origins;
use raw::RawConfig;

/// Read the config file at `path`, apply `overrides`, validate.
///
/// A relative `grid.map` is resolved against the directory of `path`.
pub fn load(path: &Path, overrides: &[String]) -> Result<Params, ConfigError> {
    let text = fs::read_to_string(path).map_err(|error| ConfigError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    run(&text, Origin::File(path.to_path_buf()), base_dir, overrides)
}

/// Parse config `text` (no file name in messages), apply `overrides`, validate.
///
/// A relative `grid.map` is resolved against `base_dir`.
pub fn parse(text: &str, base_dir: &Path, overrides: &[String]) -> Result<Params, ConfigError> {
    run(text, Origin::Text, base_dir, overrides)
}

fn run(
    text: &str,
    file: Origin,
    base_dir: &Path,
    overrides: &[String],
) -> Result<Params, ConfigError> {
    let mut table: Table = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        origin: file.clone(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    let mut origins = Origins::new(file);
    overrides::apply(&mut table, overrides, &mut origins)?;
    schema::check(&table, &origins)?;
    let raw: RawConfig =
        table
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Deserialize {
                origin: origins.file(),
                message: e.to_string().trim_end().replace('\n', " "),
            })?;
    validate::validate(raw, &origins, base_dir)
}
