//! `[[expect]]` of scenario files, in one place: each check is read with the config (and refused
//! with the reason), its report paths are checked against the report's layout before anything
//! runs, and it is evaluated over the model's typed report (`Observed`). `hgmp scenario` only
//! runs the missions and prints what this module says.

mod check;
mod eval;
mod layout;

use toml::Value;

use crate::error::{ConfigError, Origin};
use crate::faults::{err, tick};

pub use check::{Check, Op, Operand};
pub use eval::{Observed, Run};
pub use layout::{check_paths, did_you_mean};

/// One `[[expect]]` of a scenario file: a check on the report (`hgmp scenario` reads it;
/// `hgmp run` ignores it).
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    /// E.g. `tasks.lost == 0`, `invariant`, `agent gatherer:1 alive`, `detected within 2`.
    pub check: Check,
    /// Check the report as it was after this many ticks (default: at the end).
    pub at: Option<u32>,
}

/// The `expect` value of a config: a list of `[[expect]]` tables.
pub(crate) fn read(v: Option<Value>, origin: &Origin) -> Result<Vec<Expectation>, ConfigError> {
    let Some(v) = v else { return Ok(Vec::new()) };
    let Value::Array(list) = v else {
        return Err(err(
            origin,
            "expect",
            "write each expectation as an [[expect]] table",
        ));
    };
    let mut out = Vec::new();
    for (i, e) in list.iter().enumerate() {
        let entry = format!("expect[{i}]");
        let Value::Table(t) = e else {
            return Err(err(origin, &entry, "not a table: write [[expect]]"));
        };
        if let Some(k) = t.keys().find(|k| !["check", "at"].contains(&k.as_str())) {
            return Err(err(
                origin,
                &entry,
                format!("unknown key `{k}` (keys: check, at)"),
            ));
        }
        let check = match t.get("check") {
            Some(Value::String(s)) if !s.trim().is_empty() => {
                Check::parse(s.trim()).map_err(|why| err(origin, &entry, why))?
            }
            _ => {
                return Err(err(
                    origin,
                    &entry,
                    "`check` (a non-empty string) is missing",
                ));
            }
        };
        out.push(Expectation {
            check,
            at: tick(t, "at", origin, &entry)?,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expectations_read_with_their_tick() {
        let t: toml::Table = toml::from_str(
            "[[expect]]\ncheck = \" tasks.lost == 0 \"\n[[expect]]\ncheck = \"invariant\"\nat = 5\n",
        )
        .unwrap();
        let e = read(t.get("expect").cloned(), &Origin::Text).unwrap();
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].check.to_string(), "tasks.lost == 0");
        assert_eq!((e[0].at, e[1].at), (None, Some(5)));
        let bad: toml::Table = toml::from_str("[[expect]]\ncheck = \"tasks.lost is 0\"\n").unwrap();
        let msg = read(bad.get("expect").cloned(), &Origin::Text)
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with("expect[0]: `tasks.lost is 0`: unknown operator"),
            "{msg}"
        );
    }
}
