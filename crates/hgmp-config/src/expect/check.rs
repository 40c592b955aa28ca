//! The check language of `[[expect]]`, typed: read (and refused, with the reason) when the
//! config is read. A check is one of:
//!
//! - `PATH OP VALUE`: a number of the report by its dotted path, as in the JSON report
//!   (`tasks.lost`, `mission.gathered`, `faults.detections.0.after_ticks`, `config.gatherer_queue`,
//!   `run.leftovers`), OP one of `== != < <= > >=`, VALUE a number or another path
//!   (`faults.detected == faults.injected`);
//! - `invariant`: no task lost or counted twice, and the invariant held at every tick;
//! - `agent ROLE:INDEX alive` / `dead`: whether the world counted the agent in at the end;
//! - `detected within K`: every fault that lost its agent (a kill or crash carried out) was
//!   detected at most K ticks after it;
//! - `recovered within K`: every detected fault's agent was back at most K ticks later.

use hgmp_model::messages::AgentId;
use std::fmt;

/// A comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl Op {
    fn parse(text: &str) -> Option<Op> {
        Some(match text {
            "==" => Op::Eq,
            "!=" => Op::Ne,
            "<" => Op::Lt,
            "<=" => Op::Le,
            ">" => Op::Gt,
            ">=" => Op::Ge,
            _ => return None,
        })
    }

    pub fn symbol(self) -> &'static str {
        match self {
            Op::Eq => "==",
            Op::Ne => "!=",
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
        }
    }

    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Op::Eq => a == b,
            Op::Ne => a != b,
            Op::Lt => a < b,
            Op::Le => a <= b,
            Op::Gt => a > b,
            Op::Ge => a >= b,
        }
    }
}

/// A side of a comparison: a number, or a dotted path into the report.
#[derive(Clone, Debug, PartialEq)]
pub enum Operand {
    Number(f64),
    Path(String),
}

impl fmt::Display for Operand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Operand::Number(x) => write!(f, "{x}"),
            Operand::Path(p) => f.write_str(p),
        }
    }
}

/// One check of an `[[expect]]`.
#[derive(Clone, Debug, PartialEq)]
pub enum Check {
    Compare { lhs: Operand, op: Op, rhs: Operand },
    Invariant,
    Agent { agent: AgentId, alive: bool },
    DetectedWithin(u64),
    RecoveredWithin(u64),
}

const FORMS: &str = "write PATH OP VALUE, invariant, agent ROLE:INDEX alive|dead, detected \
                     within K or recovered within K";

fn operand(text: &str) -> Operand {
    match text.parse::<f64>() {
        Ok(x) => Operand::Number(x),
        Err(_) => Operand::Path(text.to_owned()),
    }
}

impl Check {
    /// Read a check; the error says what is wrong and what can be written.
    pub fn parse(text: &str) -> Result<Check, String> {
        let words: Vec<&str> = text.split_whitespace().collect();
        let ticks = |k: &str| {
            k.parse::<u64>()
                .map_err(|_| format!("`{text}`: `{k}` is not a number of ticks"))
        };
        match words.as_slice() {
            ["invariant"] => Ok(Check::Invariant),
            ["agent", a, state @ ("alive" | "dead")] => Ok(Check::Agent {
                agent: AgentId::parse(a).ok_or_else(|| {
                    format!("`{text}`: `{a}` is not an agent (write ROLE:INDEX, e.g. gatherer:1)")
                })?,
                alive: *state == "alive",
            }),
            ["detected", "within", k] => Ok(Check::DetectedWithin(ticks(k)?)),
            ["recovered", "within", k] => Ok(Check::RecoveredWithin(ticks(k)?)),
            [lhs, op, rhs] => {
                let op = Op::parse(op).ok_or_else(|| {
                    format!("`{text}`: unknown operator `{op}` (use == != < <= > >=)")
                })?;
                Ok(Check::Compare {
                    lhs: operand(lhs),
                    op,
                    rhs: operand(rhs),
                })
            }
            _ => Err(format!("cannot read `{text}`: {FORMS}")),
        }
    }

    /// The report paths the check reads (to check them against the report before a run).
    pub fn paths(&self) -> Vec<&str> {
        match self {
            Check::Compare { lhs, rhs, .. } => [lhs, rhs]
                .into_iter()
                .filter_map(|o| match o {
                    Operand::Path(p) => Some(p.as_str()),
                    Operand::Number(_) => None,
                })
                .collect(),
            _ => Vec::new(),
        }
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Check::Compare { lhs, op, rhs } => write!(f, "{lhs} {} {rhs}", op.symbol()),
            Check::Invariant => f.write_str("invariant"),
            Check::Agent { agent, alive } => {
                write!(f, "agent {agent} {}", if *alive { "alive" } else { "dead" })
            }
            Check::DetectedWithin(k) => write!(f, "detected within {k}"),
            Check::RecoveredWithin(k) => write!(f, "recovered within {k}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_reads_and_prints_back() {
        for text in [
            "tasks.lost == 0",
            "faults.detected == faults.injected",
            "mission.gathered >= 1.5",
            "invariant",
            "agent gatherer:1 alive",
            "agent hunter:0 dead",
            "detected within 2",
            "recovered within 10",
        ] {
            assert_eq!(Check::parse(text).unwrap().to_string(), text);
        }
        assert_eq!(
            Check::parse("a.b < c.d").unwrap().paths(),
            vec!["a.b", "c.d"]
        );
    }

    #[test]
    fn bad_checks_say_why() {
        // Three words read as PATH OP VALUE: the operator is what is wrong.
        assert!(
            Check::parse("make it so")
                .unwrap_err()
                .contains("unknown operator `it`")
        );
        assert!(
            Check::parse("make it")
                .unwrap_err()
                .starts_with("cannot read")
        );
        assert!(
            Check::parse("tasks.lost is 0")
                .unwrap_err()
                .contains("unknown operator `is`")
        );
        assert!(Check::parse("detected within soon").is_err());
        assert!(Check::parse("agent robot:1 alive").is_err());
    }
}
