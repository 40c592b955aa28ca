//! The line protocol between a supervised world (`hgmp world --supervised`) and its launcher,
//! over the world's standard input and output. It lets the launcher inject faults and restart
//! agents *between* ticks, so that a fault scheduled for tick T hits every run at the same
//! point of the mission:
//!
//! ```text
//! world -> launcher   tick T                  tick T is about to begin; the world waits
//! launcher -> world   go T [AGENT ...]        begin it; first wait for these (restarted) agents
//! world -> launcher   lost AGENT T HOW        the world gave up on AGENT in tick T (HOW: dead-node|deadline)
//! world -> launcher   rejoined AGENT T N      AGENT is back from tick T with N tasks recovered
//! ```
//!
//! AGENT is `role:index` (`gatherer:1`). `progress` lines (see `launch::Progress`) go the same
//! way. Unsupervised worlds (started by hand) neither print nor wait for any of this.

use hgmp_model::messages::{AgentId, Role};
use std::io::{BufRead, Write};

/// Parse `role:index`.
pub fn parse_agent(text: &str) -> Option<AgentId> {
    let (role, index) = text.split_once(':')?;
    let role = match role {
        "hunter" => Role::Hunter,
        "gatherer" => Role::Gatherer,
        "generalist" => Role::Generalist,
        _ => return None,
    };
    Some(AgentId {
        role,
        index: index.parse().ok()?,
    })
}

/// How the world noticed a lost agent.
pub const DEAD_NODE: &str = "dead-node";
pub const DEADLINE: &str = "deadline";

/// A line the world prints for its launcher.
#[derive(Clone, Debug, PartialEq)]
pub enum WorldLine {
    Tick(u32),
    Lost {
        agent: AgentId,
        tick: u32,
        how: String,
    },
    Rejoined {
        agent: AgentId,
        tick: u32,
        recovered: u32,
    },
}

impl WorldLine {
    pub fn line(&self) -> String {
        match self {
            WorldLine::Tick(t) => format!("tick {t}"),
            WorldLine::Lost { agent, tick, how } => format!("lost {agent} {tick} {how}"),
            WorldLine::Rejoined {
                agent,
                tick,
                recovered,
            } => format!("rejoined {agent} {tick} {recovered}"),
        }
    }

    pub fn parse(line: &str) -> Option<WorldLine> {
        let w: Vec<&str> = line.split(' ').collect();
        match w.as_slice() {
            ["tick", t] => Some(WorldLine::Tick(t.parse().ok()?)),
            ["lost", a, t, how] => Some(WorldLine::Lost {
                agent: parse_agent(a)?,
                tick: t.parse().ok()?,
                how: (*how).to_owned(),
            }),
            ["rejoined", a, t, n] => Some(WorldLine::Rejoined {
                agent: parse_agent(a)?,
                tick: t.parse().ok()?,
                recovered: n.parse().ok()?,
            }),
            _ => None,
        }
    }
}

/// `go T AGENT...`: the launcher's answer to `tick T`.
pub fn go_line(tick: u32, restarted: &[AgentId]) -> String {
    let mut s = format!("go {tick}");
    for a in restarted {
        s.push(' ');
        s.push_str(&a.to_string());
    }
    s
}

/// The world's side: print its lines, wait for `go`.
pub struct Supervisor {
    input: Box<dyn BufRead + Send>,
}

impl Supervisor {
    /// Over the process's standard input.
    pub fn stdio() -> Self {
        Supervisor {
            input: Box::new(std::io::BufReader::new(std::io::stdin())),
        }
    }

    pub fn say(&self, line: &WorldLine) {
        // The launcher may be gone: a closed pipe must not end the mission.
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{}", line.line());
        let _ = out.flush();
    }

    /// Announce tick `tick` and wait for the launcher's `go`; the agents it restarted. An
    /// error if the launcher is gone or answers something else.
    pub fn begin(&mut self, tick: u32) -> Result<Vec<AgentId>, String> {
        self.say(&WorldLine::Tick(tick));
        let mut line = String::new();
        let n = self
            .input
            .read_line(&mut line)
            .map_err(|e| format!("reading the launcher's answer: {e}"))?;
        if n == 0 {
            return Err("the launcher closed the world's input".into());
        }
        let mut words = line.split_whitespace();
        if words.next() != Some("go") {
            return Err(format!(
                "unexpected line from the launcher: {:?}",
                line.trim()
            ));
        }
        let t: Option<u32> = words.next().and_then(|w| w.parse().ok());
        if t != Some(tick) {
            return Err(format!(
                "the launcher answered {:?} to tick {tick}",
                line.trim()
            ));
        }
        words
            .map(|w| parse_agent(w).ok_or_else(|| format!("bad agent {w:?} in {line:?}")))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip() {
        for l in [
            WorldLine::Tick(7),
            WorldLine::Lost {
                agent: AgentId::gatherer(1),
                tick: 9,
                how: DEAD_NODE.into(),
            },
            WorldLine::Rejoined {
                agent: AgentId::hunter(3),
                tick: 11,
                recovered: 2,
            },
        ] {
            assert_eq!(WorldLine::parse(&l.line()), Some(l));
        }
        assert_eq!(WorldLine::parse("progress 1 2 3 4"), None);
        assert_eq!(parse_agent("robot:1"), None);
        assert_eq!(parse_agent("hunter:x"), None);
    }

    #[test]
    fn the_world_waits_for_its_go() {
        let input = format!("{}\n", go_line(5, &[AgentId::gatherer(0)]));
        let mut s = Supervisor {
            input: Box::new(std::io::Cursor::new(input.into_bytes())),
        };
        assert_eq!(s.begin(5).unwrap(), vec![AgentId::gatherer(0)]);
        // Input closed: an error, not a hang.
        assert!(s.begin(6).is_err());
        let mut s = Supervisor {
            input: Box::new(std::io::Cursor::new(b"go 4\n".to_vec())),
        };
        assert!(s.begin(5).unwrap_err().contains("answered"));
    }
}
