//! Config text and `--set` overrides through `hgmp_config::parse_mission`.
//!
//! Refused input: the message must name what is wrong. Every variant of `ConfigError` says what
//! it is about (a key, an override, a line), and the check holds the message to it: the key
//! appears in backticks and is a documented key or section (or, for an unknown key, the key as
//! written), a syntax error has toml's line and column, a map error the map's line, an error
//! blamed on an override starts with that override. Accepted input: for a small grid, the world
//! must build (or refuse with a message) without panicking.

use std::path::Path;

use hgmp_config::{ConfigError, Mission, Origin, keys};
use hgmp_model::world::World;

/// The text of `config/paper.toml`, the base of the override target.
pub const PAPER: &str = include_str!("../../../config/paper.toml");

/// Grids up to this many tiles are built into a world when a config is accepted (bigger ones
/// would make every fuzz input slow; the parser is checked on them all the same).
const MAX_WORLD_TILES: u64 = 128 * 128;

/// Target `config_toml`: `data` (UTF-8 only, as a config file must be) as a config file.
pub fn config_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    check_parse(text, crate::config_dir(), &[]);
}

/// Target `config_override`: each line of `data` is one `KEY=VALUE` override on the paper config
/// (a final newline does not make an empty override).
pub fn config_override(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    check_parse(PAPER, crate::config_dir(), &overrides_of(text));
}

/// The overrides of a `config_override` input.
pub fn overrides_of(text: &str) -> Vec<String> {
    let text = text.strip_suffix('\n').unwrap_or(text);
    text.split('\n').map(str::to_owned).collect()
}

/// Parse `text` with `overrides` (relative maps from `base`) and check the outcome.
pub fn check_parse(text: &str, base: &Path, overrides: &[String]) {
    match hgmp_config::parse_mission(text, base, overrides) {
        Ok(mission) => check_accepted(&mission),
        Err(e) => check_refused(&e, overrides),
    }
}

/// An accepted config builds its world (small grids only) or is refused with a message.
pub fn check_accepted(mission: &Mission) {
    let p = &mission.params;
    assert!(p.grid_width >= 1 && p.grid_height >= 1, "accepted {p:?}");
    assert!(p.tasks >= 1, "accepted a mission without tasks: {p:?}");
    assert!(
        p.agent_count() >= 1,
        "accepted a mission without agents: {p:?}"
    );
    if u64::from(p.grid_width) * u64::from(p.grid_height) <= MAX_WORLD_TILES
        && let Err(e) = World::new(p)
    {
        assert!(!e.to_string().trim().is_empty(), "empty world error {e:?}");
    }
}

/// `name` in backticks, as every message quotes keys.
fn quoted(name: &str) -> String {
    format!("`{name}`")
}

/// A documented key, or a section of documented keys (`grid`, `agents.speed`).
fn is_known(name: &str) -> bool {
    keys().iter().any(|k| {
        k.name == name
            || k.name
                .strip_prefix(name)
                .is_some_and(|rest| rest.starts_with('.'))
    })
}

/// The message of a refused config must name what is wrong.
pub fn check_refused(e: &ConfigError, overrides: &[String]) {
    let msg = e.to_string();
    let fail = |why: &str| -> ! { panic!("{why}\n  message: {msg}\n  error: {e:?}") };
    if msg.trim().is_empty() {
        fail("empty message");
    }
    let origin = match e {
        ConfigError::Syntax { origin, .. }
        | ConfigError::UnknownKey { origin, .. }
        | ConfigError::WrongType { origin, .. }
        | ConfigError::OutOfRange { origin, .. }
        | ConfigError::NotFinite { origin, .. }
        | ConfigError::NotAllowed { origin, .. }
        | ConfigError::Conflict { origin, .. }
        | ConfigError::MapRead { origin, .. }
        | ConfigError::Map { origin, .. } => Some(origin),
        _ => None,
    };
    if let Some(Origin::Override(text)) = origin {
        if !overrides.contains(text) {
            fail("blames an override that was not given");
        }
        if !msg.starts_with(&format!("override `{text}`: ")) {
            fail("does not start with the override it blames");
        }
    }
    let (named, why) = match e {
        ConfigError::Syntax { message, .. } => (
            message.contains("line ") && message.contains("column "),
            "a syntax error without line and column",
        ),
        ConfigError::MalformedOverride { text, .. } => (
            overrides.contains(text) && msg.contains(&quoted(text)),
            "does not name the malformed override",
        ),
        ConfigError::UnknownKey { key, .. } => {
            (msg.contains(&quoted(key)), "does not name the unknown key")
        }
        ConfigError::WrongType { key, .. }
        | ConfigError::OutOfRange { key, .. }
        | ConfigError::NotFinite { key, .. }
        | ConfigError::NotAllowed { key, .. } => (
            is_known(key) && msg.contains(&quoted(key)),
            "does not name the key, or names one that is not documented",
        ),
        ConfigError::Conflict { keys, .. } => (
            !keys.is_empty() && keys.iter().all(|k| is_known(k) && msg.contains(&quoted(k))),
            "a conflict whose message does not name each of its (documented) keys",
        ),
        ConfigError::MapRead { .. } => (
            msg.contains("`grid.map`"),
            "a map that cannot be read, without `grid.map`",
        ),
        ConfigError::Map { error, .. } => (
            msg.contains("`grid.map`") && msg.contains(&format!("line {}: ", error.line)),
            "a bad map without `grid.map` and the map's line",
        ),
        _ => (true, ""),
    };
    if !named {
        fail(why);
    }
}
