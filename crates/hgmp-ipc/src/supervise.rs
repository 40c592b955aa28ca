//! The line protocol between a world started by a launcher (`hgmp world --launched`) and its
//! launcher (`hgmp run`), over the world's standard input and output. It lets the launcher
//! tell the world what it sees of the agent processes at any time (an agent's process exited,
//! even before it joined), inject faults and restart agents *between* ticks (with
//! `--supervised`, so that a fault scheduled for tick T hits every run at the same point), and
//! end the mission; and it carries the world's reports back, so that the launcher needs no
//! file of its own. The world's input closing means the launcher is gone: the world ends the
//! mission at once (writing its report where the user asked for one), so that nothing runs on
//! without its launcher.
//!
//! ```text
//! world -> launcher   ready                   services made, mission file written: start agents
//! world -> launcher   started                 every agent joined; the mission runs
//! world -> launcher   tick T                  (supervised) tick T is about to begin; the world waits
//! launcher -> world   go T [AGENT ...]        (supervised) begin it; first wait for these (restarted) agents
//! launcher -> world   died AGENT PID          the process PID of AGENT exited
//! launcher -> world   stop REASON...          end the mission now (the report is marked incomplete)
//! world -> launcher   lost AGENT T HOW        the world gave up on AGENT in tick T (HOW: dead-node|exited|deadline)
//! world -> launcher   rejoined AGENT T N      AGENT is back from tick T with N tasks recovered
//! world -> launcher   report KIND LEN         then LEN bytes of a JSON report (KIND: final, partial, tick-T)
//! world -> launcher   digests LEN             then LEN bytes of per-tick digests
//! ```
//!
//! AGENT is `role:index` (`gatherer:1`). `progress` lines (see `launch::Progress`) go the same
//! way. Worlds started by hand neither print nor read any of this.

use crate::error::Stop;
use hgmp_model::messages::AgentId;
use std::io::{BufRead, Write};
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError, channel};
use std::time::Duration;

/// Parse `role:index`.
pub fn parse_agent(text: &str) -> Option<AgentId> {
    AgentId::parse(text)
}

/// How the world noticed a lost agent.
pub const DEAD_NODE: &str = "dead-node";
pub const EXITED: &str = "exited";
pub const DEADLINE: &str = "deadline";

/// A line the world prints for its launcher.
#[derive(Clone, Debug, PartialEq)]
pub enum WorldLine {
    Ready,
    Started,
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
    /// A block of `len` bytes follows: a report (`kind` final, partial or tick-T) or, with
    /// kind `digests`, the digests.
    Block {
        kind: String,
        len: usize,
    },
}

impl WorldLine {
    pub fn line(&self) -> String {
        match self {
            WorldLine::Ready => "ready".into(),
            WorldLine::Started => "started".into(),
            WorldLine::Tick(t) => format!("tick {t}"),
            WorldLine::Lost { agent, tick, how } => format!("lost {agent} {tick} {how}"),
            WorldLine::Rejoined {
                agent,
                tick,
                recovered,
            } => format!("rejoined {agent} {tick} {recovered}"),
            WorldLine::Block { kind, len } if kind == "digests" => format!("digests {len}"),
            WorldLine::Block { kind, len } => format!("report {kind} {len}"),
        }
    }

    pub fn parse(line: &str) -> Option<WorldLine> {
        let w: Vec<&str> = line.split(' ').collect();
        match w.as_slice() {
            ["ready"] => Some(WorldLine::Ready),
            ["started"] => Some(WorldLine::Started),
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
            ["report", kind, len] => Some(WorldLine::Block {
                kind: (*kind).to_owned(),
                len: len.parse().ok()?,
            }),
            ["digests", len] => Some(WorldLine::Block {
                kind: "digests".into(),
                len: len.parse().ok()?,
            }),
            _ => None,
        }
    }
}

/// Print one line (and a block of bytes after it) for the launcher. The launcher may be gone:
/// a closed pipe must not end the mission (the world sees the launcher go on its input).
pub fn say(line: &WorldLine, block: Option<&str>) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", line.line());
    if let Some(b) = block {
        let _ = out.write_all(b.as_bytes());
    }
    let _ = out.flush();
}

/// Send `text` as a block of `kind` (a report, or `digests`).
pub fn say_block(kind: &str, text: &str) {
    let line = WorldLine::Block {
        kind: kind.to_owned(),
        len: text.len(),
    };
    say(&line, Some(text));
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

/// `died AGENT PID`.
pub fn died_line(agent: AgentId, pid: u32) -> String {
    format!("died {agent} {pid}")
}

/// `stop REASON`.
pub fn stop_line(reason: &str) -> String {
    format!("stop {}", reason.replace('\n', " "))
}

/// What the launcher says, as the world reads it.
#[derive(Clone, Debug, PartialEq)]
enum FromLauncher {
    Go(u32, Vec<AgentId>),
    Died(AgentId, u32),
    Stop(String),
    /// Its input closed or failed: the launcher is gone.
    Gone(String),
    Bad(String),
}

fn parse_from_launcher(line: &str) -> FromLauncher {
    let line = line.trim_end();
    let mut words = line.split(' ');
    match words.next() {
        Some("go") => {
            let Some(t) = words.next().and_then(|w| w.parse().ok()) else {
                return FromLauncher::Bad(line.into());
            };
            let agents: Option<Vec<AgentId>> = words.map(parse_agent).collect();
            match agents {
                Some(a) => FromLauncher::Go(t, a),
                None => FromLauncher::Bad(line.into()),
            }
        }
        Some("died") => match (
            words.next().and_then(parse_agent),
            words.next().and_then(|w| w.parse().ok()),
        ) {
            (Some(a), Some(pid)) => FromLauncher::Died(a, pid),
            _ => FromLauncher::Bad(line.into()),
        },
        Some("stop") => FromLauncher::Stop(line.strip_prefix("stop ").unwrap_or("").to_owned()),
        _ => FromLauncher::Bad(line.into()),
    }
}

/// The world's side: its launcher's lines, read by a thread of their own so that the world
/// can look at them at any point of its loop without blocking.
pub struct Supervisor {
    rx: Receiver<FromLauncher>,
    /// Wait for `go` before every tick (faults or restarts are played).
    per_tick: bool,
    gos: Vec<(u32, Vec<AgentId>)>,
    died: Vec<(AgentId, u32)>,
    ended: Option<Stop>,
}

impl Supervisor {
    /// Over the process's standard input.
    pub fn stdio(per_tick: bool) -> Self {
        Self::over(std::io::BufReader::new(std::io::stdin()), per_tick)
    }

    fn over(mut input: impl BufRead + Send + 'static, per_tick: bool) -> Self {
        let (tx, rx) = channel();
        std::thread::Builder::new()
            .name("launcher".into())
            .spawn(move || {
                loop {
                    let mut line = String::new();
                    let msg = match input.read_line(&mut line) {
                        Ok(0) => FromLauncher::Gone("its input closed".into()),
                        Ok(_) => parse_from_launcher(&line),
                        Err(e) => FromLauncher::Gone(format!("reading its input failed: {e}")),
                    };
                    let last = matches!(msg, FromLauncher::Gone(_));
                    if tx.send(msg).is_err() || last {
                        return;
                    }
                }
            })
            .expect("a thread for the launcher's lines");
        Supervisor {
            rx,
            per_tick,
            gos: Vec::new(),
            died: Vec::new(),
            ended: None,
        }
    }

    /// Whether the world waits for `go` before every tick.
    pub fn per_tick(&self) -> bool {
        self.per_tick
    }

    fn take(&mut self, m: FromLauncher) {
        match m {
            FromLauncher::Go(t, a) => self.gos.push((t, a)),
            FromLauncher::Died(a, pid) => self.died.push((a, pid)),
            FromLauncher::Stop(why) => {
                self.ended.get_or_insert(Stop::ByLauncher(why));
            }
            FromLauncher::Gone(why) => {
                self.ended.get_or_insert(Stop::LauncherGone(why));
            }
            FromLauncher::Bad(line) => {
                self.ended.get_or_insert(Stop::BadLine(line));
            }
        }
    }

    /// Read what has come, without waiting.
    pub fn poll(&mut self) {
        loop {
            match self.rx.try_recv() {
                Ok(m) => self.take(m),
                Err(TryRecvError::Empty) => return,
                Err(TryRecvError::Disconnected) => {
                    self.take(FromLauncher::Gone("its input closed".into()));
                    return;
                }
            }
        }
    }

    /// Why the mission must end now (the launcher said stop, or is gone), if it must.
    pub fn ended(&mut self) -> Option<Stop> {
        self.poll();
        self.ended.clone()
    }

    /// Agent processes that exited (agent, pid), in the order the launcher saw them.
    pub fn take_died(&mut self) -> Vec<(AgentId, u32)> {
        self.poll();
        std::mem::take(&mut self.died)
    }

    pub fn say(&self, line: &WorldLine) {
        say(line, None);
    }

    /// Announce tick `tick` and wait for the launcher's `go` (checking `interrupted` while
    /// waiting); the agents it restarted. An error if the launcher is gone, stops the
    /// mission, or answers something else.
    pub fn begin(
        &mut self,
        tick: u32,
        interrupted: impl Fn() -> bool,
    ) -> Result<Vec<AgentId>, Stop> {
        self.say(&WorldLine::Tick(tick));
        loop {
            self.poll();
            // A `go` the launcher said before it went counts.
            if let Some((t, _)) = self.gos.first() {
                if *t != tick {
                    return Err(Stop::WrongGo { go: *t, tick });
                }
                return Ok(self.gos.remove(0).1);
            }
            if let Some(why) = &self.ended {
                return Err(why.clone());
            }
            if interrupted() {
                return Err(Stop::Signal);
            }
            match self.rx.recv_timeout(Duration::from_millis(50)) {
                Ok(m) => self.take(m),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    self.take(FromLauncher::Gone("its input closed".into()))
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip() {
        for l in [
            WorldLine::Ready,
            WorldLine::Started,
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
            WorldLine::Block {
                kind: "final".into(),
                len: 12,
            },
            WorldLine::Block {
                kind: "digests".into(),
                len: 0,
            },
        ] {
            assert_eq!(WorldLine::parse(&l.line()), Some(l));
        }
        assert_eq!(WorldLine::parse("progress 1 2 3 4"), None);
        assert_eq!(parse_agent("robot:1"), None);
        assert_eq!(parse_agent("hunter:x"), None);
    }

    fn over(text: &str, per_tick: bool) -> Supervisor {
        Supervisor::over(std::io::Cursor::new(text.as_bytes().to_vec()), per_tick)
    }

    #[test]
    fn the_world_waits_for_its_go() {
        let input = format!("{}\n", go_line(5, &[AgentId::gatherer(0)]));
        let mut s = over(&input, true);
        assert_eq!(s.begin(5, || false).unwrap(), vec![AgentId::gatherer(0)]);
        // Input closed: an error, not a hang.
        let e = s.begin(6, || false).unwrap_err().to_string();
        assert!(e.contains("the launcher is gone"), "{e}");
        let mut s = over("go 4\n", true);
        let e = s.begin(5, || false).unwrap_err();
        assert_eq!(e, Stop::WrongGo { go: 4, tick: 5 });
        assert_eq!(e.to_string(), "the launcher answered go 4 to tick 5");
    }

    #[test]
    fn deaths_and_stops_come_at_any_time() {
        let input = format!(
            "{}\n{}\n{}\n",
            died_line(AgentId::hunter(1), 42),
            go_line(0, &[]),
            stop_line("every agent was lost")
        );
        let mut s = over(&input, true);
        assert_eq!(s.begin(0, || false).unwrap(), vec![]);
        assert_eq!(s.take_died(), vec![(AgentId::hunter(1), 42)]);
        let end = std::time::Instant::now() + Duration::from_secs(5);
        while s.ended().is_none() && std::time::Instant::now() < end {
            std::thread::sleep(Duration::from_millis(1));
        }
        let why = s.ended().unwrap();
        assert_eq!(why, Stop::ByLauncher("every agent was lost".into()));
        assert_eq!(
            why.to_string(),
            "stopped by the launcher: every agent was lost"
        );
        assert!(s.begin(1, || false).is_err());
        assert_eq!(
            parse_from_launcher("died robot:1 4"),
            FromLauncher::Bad("died robot:1 4".into())
        );
    }
}
