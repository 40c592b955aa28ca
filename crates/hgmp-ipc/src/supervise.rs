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
//! launcher -> world   played T AGENT CAUSE OUTCOME   (supervised, before its go) what the fault plan did
//!                                             at the start of tick T (CAUSE: fault:KIND:DURATION:PHASE,
//!                                             restart or over; OUTCOME: lost:PHASE, absent, back, rejoined
//!                                             or skip:WHY)
//! launcher -> world   go T [AGENT ...]        (supervised) begin it; first wait for these (restarted) agents
//! launcher -> world   died AGENT PID          the process PID of AGENT exited
//! launcher -> world   stop REASON...          end the mission now (the report is marked incomplete)
//! world -> launcher   lost AGENT T HOW        the world gave up on AGENT in tick T, unplanned (HOW: dead-node|exited|deadline)
//! world -> launcher   rejoined AGENT T N      AGENT is back from tick T with N tasks recovered
//! world -> launcher   report KIND LEN         then LEN bytes (KIND: final, partial, tick-T reports; timings)
//! world -> launcher   digests LEN             then LEN bytes of per-tick digests
//! world -> launcher   progress T I G ETA      tick T of I done, G tasks gathered, the model's eta_t
//! ```
//!
//! AGENT is `role:index` (`gatherer:1`). Each direction is one enum ([`WorldLine`],
//! [`LauncherLine`]) that writes and parses its lines, here and nowhere else. Worlds started by
//! hand neither print nor read any of this.

use crate::error::Stop;
use hgmp_model::fault_plan::{Cause, Change, Played, Skip};
use hgmp_model::faults::{Cut, FaultEvent, FaultKind};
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

/// One line of the world's progress (`--progress` output).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    pub tick: u32,
    pub iterations: u32,
    pub gathered: u32,
    pub eta_t: f64,
}

impl Progress {
    /// The line the world prints.
    pub fn line(&self) -> String {
        WorldLine::Progress(*self).line()
    }
}

/// What the bytes after a `report` or `digests` line are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockKind {
    /// The report at the end of the mission (`report final`).
    Final,
    /// The report so far, marked incomplete (`report partial`), every few ticks.
    Partial,
    /// The report after tick T (`report tick-T`, for `--snapshot-at T`).
    Snapshot(u32),
    /// The world's and its agents' measurements (`report timings`, with `--timings`).
    Timings,
    /// Every tick's digest (`digests`).
    Digests,
}

impl BlockKind {
    /// The word after `report` (none for the digests, which have a line of their own).
    fn report_word(self) -> Option<String> {
        match self {
            BlockKind::Final => Some("final".into()),
            BlockKind::Partial => Some("partial".into()),
            BlockKind::Snapshot(t) => Some(format!("tick-{t}")),
            BlockKind::Timings => Some("timings".into()),
            BlockKind::Digests => None,
        }
    }

    fn from_report_word(word: &str) -> Option<BlockKind> {
        match word {
            "final" => Some(BlockKind::Final),
            "partial" => Some(BlockKind::Partial),
            "timings" => Some(BlockKind::Timings),
            _ => Some(BlockKind::Snapshot(
                word.strip_prefix("tick-")?.parse().ok()?,
            )),
        }
    }
}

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
    /// A block of `len` bytes follows.
    Block {
        kind: BlockKind,
        len: usize,
    },
    Progress(Progress),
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
            WorldLine::Block { kind, len } => match kind.report_word() {
                Some(word) => format!("report {word} {len}"),
                None => format!("digests {len}"),
            },
            WorldLine::Progress(p) => format!(
                "progress {} {} {} {}",
                p.tick, p.iterations, p.gathered, p.eta_t
            ),
        }
    }

    /// The line `line` says, if it is one of the world's (anything else is not for the
    /// launcher: a world's log line, say).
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
                kind: BlockKind::from_report_word(kind)?,
                len: len.parse().ok()?,
            }),
            ["digests", len] => Some(WorldLine::Block {
                kind: BlockKind::Digests,
                len: len.parse().ok()?,
            }),
            ["progress", t, i, g, eta] => Some(WorldLine::Progress(Progress {
                tick: t.parse().ok()?,
                iterations: i.parse().ok()?,
                gathered: g.parse().ok()?,
                eta_t: eta.parse().ok()?,
            })),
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

/// Send `text` as a block of `kind`.
pub fn say_block(kind: BlockKind, text: &str) {
    let line = WorldLine::Block {
        kind,
        len: text.len(),
    };
    say(&line, Some(text));
}

/// A line the launcher writes to its world.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LauncherLine {
    /// `played T AGENT CAUSE OUTCOME`: what the fault plan did at the start of tick T (before
    /// that tick's `go`).
    Played(Played),
    /// `go T AGENT...`: the answer to `tick T`; first wait for these (restarted) agents.
    Go(u32, Vec<AgentId>),
    /// `died AGENT PID`: the process PID of AGENT exited.
    Died(AgentId, u32),
    /// `stop REASON`: end the mission now.
    Stop(String),
}

impl LauncherLine {
    pub fn line(&self) -> String {
        match self {
            LauncherLine::Played(p) => format!(
                "played {} {} {} {}",
                p.tick,
                p.agent,
                cause_word(&p.cause),
                outcome_word(p.outcome)
            ),
            LauncherLine::Go(tick, restarted) => {
                let mut s = format!("go {tick}");
                for a in restarted {
                    s.push(' ');
                    s.push_str(&a.to_string());
                }
                s
            }
            LauncherLine::Died(agent, pid) => format!("died {agent} {pid}"),
            LauncherLine::Stop(reason) => format!("stop {}", reason.replace('\n', " ")),
        }
    }

    /// The line `line` says (a trailing newline allowed), if it is one.
    pub fn parse(line: &str) -> Option<LauncherLine> {
        let line = line.trim_end();
        let mut words = line.split(' ');
        match words.next()? {
            "played" => {
                let tick = words.next()?.parse().ok()?;
                let agent = parse_agent(words.next()?)?;
                let cause = parse_cause(words.next()?, tick, agent)?;
                let outcome = parse_outcome(words.next()?)?;
                words
                    .next()
                    .is_none()
                    .then_some(LauncherLine::Played(Played {
                        tick,
                        agent,
                        cause,
                        outcome,
                    }))
            }
            "go" => {
                let t = words.next()?.parse().ok()?;
                let agents: Option<Vec<AgentId>> = words.map(parse_agent).collect();
                Some(LauncherLine::Go(t, agents?))
            }
            "died" => Some(LauncherLine::Died(
                words.next().and_then(parse_agent)?,
                words.next()?.parse().ok()?,
            )),
            "stop" => Some(LauncherLine::Stop(
                line.strip_prefix("stop ").unwrap_or("").to_owned(),
            )),
            _ => None,
        }
    }
}

fn cause_word(c: &Cause) -> String {
    match c {
        Cause::Fault(f) => format!(
            "fault:{}:{}:{}",
            f.kind.name(),
            f.duration.map_or("-".into(), |d| d.to_string()),
            f.phase.name()
        ),
        Cause::Restart => "restart".into(),
        Cause::AbsenceOver => "over".into(),
    }
}

fn parse_cause(word: &str, tick: u32, agent: AgentId) -> Option<Cause> {
    match word.split(':').collect::<Vec<_>>().as_slice() {
        ["restart"] => Some(Cause::Restart),
        ["over"] => Some(Cause::AbsenceOver),
        ["fault", kind, duration, phase] => Some(Cause::Fault(FaultEvent {
            tick,
            agent,
            kind: FaultKind::from_name(kind)?,
            duration: match *duration {
                "-" => None,
                d => Some(d.parse().ok()?),
            },
            phase: Cut::from_name(phase)?,
        })),
        _ => None,
    }
}

fn outcome_word(o: Result<Change, Skip>) -> String {
    match o {
        Ok(Change::Lost(cut)) => format!("lost:{}", cut.name()),
        Ok(Change::Absent) => "absent".into(),
        Ok(Change::Back) => "back".into(),
        Ok(Change::Rejoined) => "rejoined".into(),
        Err(skip) => format!("skip:{}", skip.word()),
    }
}

fn parse_outcome(word: &str) -> Option<Result<Change, Skip>> {
    Some(match word.split_once(':') {
        Some(("lost", cut)) => Ok(Change::Lost(Cut::from_name(cut)?)),
        Some(("skip", why)) => Err(Skip::from_word(why)?),
        Some(_) => return None,
        None => match word {
            "absent" => Ok(Change::Absent),
            "back" => Ok(Change::Back),
            "rejoined" => Ok(Change::Rejoined),
            _ => return None,
        },
    })
}

/// What the launcher said at the start of a tick: what the fault plan did, and the agents it
/// restarted (whose JOIN the world waits for).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Begun {
    pub played: Vec<Played>,
    pub restarted: Vec<AgentId>,
}

/// What the launcher says, as the world reads it.
#[derive(Clone, Debug, PartialEq)]
enum FromLauncher {
    Line(LauncherLine),
    /// Its input closed or failed: the launcher is gone.
    Gone(String),
    Bad(String),
}

fn parse_from_launcher(line: &str) -> FromLauncher {
    match LauncherLine::parse(line) {
        Some(l) => FromLauncher::Line(l),
        None => FromLauncher::Bad(line.trim_end().into()),
    }
}

/// The world's side: its launcher's lines, read by a thread of their own so that the world
/// can look at them at any point of its loop without blocking.
pub struct Supervisor {
    rx: Receiver<FromLauncher>,
    /// Wait for `go` before every tick (faults or restarts are played).
    per_tick: bool,
    gos: Vec<(u32, Vec<AgentId>)>,
    /// What the plan did, for the ticks whose `go` has not been taken yet.
    played: Vec<Played>,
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
            played: Vec::new(),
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
            FromLauncher::Line(LauncherLine::Go(t, a)) => self.gos.push((t, a)),
            FromLauncher::Line(LauncherLine::Played(p)) => self.played.push(p),
            FromLauncher::Line(LauncherLine::Died(a, pid)) => self.died.push((a, pid)),
            FromLauncher::Line(LauncherLine::Stop(why)) => {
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
    /// waiting): what its fault plan did, and the agents it restarted. An error if the
    /// launcher is gone, stops the mission, or answers something else.
    pub fn begin(&mut self, tick: u32, interrupted: impl Fn() -> bool) -> Result<Begun, Stop> {
        self.say(&WorldLine::Tick(tick));
        loop {
            self.poll();
            // A `go` the launcher said before it went counts.
            if let Some((t, _)) = self.gos.first() {
                if *t != tick {
                    return Err(Stop::WrongGo { go: *t, tick });
                }
                let (now, later): (Vec<Played>, Vec<Played>) = std::mem::take(&mut self.played)
                    .into_iter()
                    .partition(|p| p.tick <= tick);
                self.played = later;
                if let Some(p) = now.iter().find(|p| p.tick != tick) {
                    return Err(Stop::WrongGo { go: p.tick, tick });
                }
                return Ok(Begun {
                    played: now,
                    restarted: self.gos.remove(0).1,
                });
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
#[path = "supervise_tests.rs"]
mod tests;
