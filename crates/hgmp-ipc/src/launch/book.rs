//! The launcher's book, sans-IO: the state machine behind `hgmp run`. The launcher's loop
//! (`launch/mod.rs`) tells it what the world said and what it saw of the agent processes
//! ([`Event`]); the book decides, by the fault schedule and the `[restart]` rules, and answers
//! with what to do ([`Action`]: start, signal or kill a process, look at them all, write a line
//! to the world). No process, pipe or clock in here: times come with the events.
//!
//! Call order: [`Launcher::handle`] an event, then [`Launcher::poll_action`] until it gives
//! none, handing each action's answer (`Look`, `Play`) back to `handle` before the next poll.
//! A tick's faults are played one at a time, in the schedule's order; then the processes are
//! looked at, so that the world hears of the deaths they caused before its `go`.

use super::journal::{Heard, Journal, Played};
use super::reports::{Collected, Reports, collect};
use super::slot::{AfterLoss, AgentSlot, EarlyDeath};
use crate::error::IpcError;
use crate::supervise::{BlockKind, LauncherLine, Progress, WorldLine};
use hgmp_config::faults::Restart;
use hgmp_model::faults::{FaultEvent, FaultKind};
use hgmp_model::messages::AgentId;
use hgmp_model::params::Params;
use std::collections::VecDeque;
use std::process::ExitStatus;
use std::time::Instant;
use tracing::{info, warn};

/// An agent process that exited, as the loop saw it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exit {
    pub agent: AgentId,
    pub pid: u32,
    pub status: ExitStatus,
}

/// What the loop tells the book.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The world made its services: the agents may start.
    Ready,
    /// Every agent joined; the mission runs.
    Started,
    /// (Supervised) tick T is about to begin; the world waits for `go`.
    Tick(u32),
    /// The world gave up on `agent`; `exit` is how the agent's current process ended, as the
    /// loop sees it now (none: still there).
    Lost {
        agent: AgentId,
        tick: u32,
        how: String,
        exit: Option<ExitStatus>,
    },
    Rejoined {
        agent: AgentId,
        tick: u32,
        recovered: u32,
    },
    Progress(Progress),
    /// A block of the world's: a report, the digests or the timings.
    Block(BlockKind, String),
    /// Nothing came from the world for a while.
    Timer,
    /// The answer to [`Action::Look`]: the processes seen exited since the last look, in slot
    /// order.
    Looked(Vec<Exit>),
    /// The answer to [`Action::Play`].
    Played(Outcome),
}

impl Event {
    /// The event a line of the world's is; a loss comes with what `exit_of` sees of the
    /// agent's current process. None for a block's line (the reader sends `Block` with its
    /// bytes).
    pub fn heard(
        line: WorldLine,
        exit_of: impl FnOnce(AgentId) -> Option<ExitStatus>,
    ) -> Option<Event> {
        Some(match line {
            WorldLine::Ready => Event::Ready,
            WorldLine::Started => Event::Started,
            WorldLine::Tick(t) => Event::Tick(t),
            WorldLine::Lost { agent, tick, how } => Event::Lost {
                agent,
                tick,
                how,
                exit: exit_of(agent),
            },
            WorldLine::Rejoined {
                agent,
                tick,
                recovered,
            } => Event::Rejoined {
                agent,
                tick,
                recovered,
            },
            WorldLine::Progress(p) => Event::Progress(p),
            WorldLine::Block { .. } => return None,
        })
    }
}

/// How playing a fault on a process went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The process was not running: nothing was sent.
    NotRunning,
    /// It was running, and the signal (if any) was sent.
    Done,
    /// Sending the signal failed.
    Failed(String),
}

/// A signal the launcher sends for a fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// SIGKILL, and the process reaped (so that the world sees a dead node at once).
    Kill,
    /// SIGSTOP, and a wait until the kernel shows the process stopped.
    Stop,
    /// SIGCONT.
    Continue,
}

/// What the book asks the loop to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Start `agent`'s process; it plays the schedule's `crash` and `silence` faults from tick
    /// `from` on.
    Spawn {
        agent: AgentId,
        from: u32,
    },
    /// Play a fault on `agent`'s process: if it runs, send `signal` (none: a fault the agent
    /// plays itself, or a `continue` of a process that is not stopped). Answer `Played`.
    Play {
        agent: AgentId,
        signal: Option<Signal>,
    },
    /// SIGKILL `agent`'s process, if it is still there, and reap it.
    Kill(AgentId),
    /// Look at every agent process; answer `Looked`.
    Look,
    Tell(LauncherLine),
    /// Hand a progress line to the caller.
    Progress(Progress),
    /// A timings mark.
    Mark(&'static str),
}

/// Where the launch stands.
#[derive(Clone, Debug, PartialEq)]
enum Stage {
    /// The world is starting; its agents start when it is ready.
    AwaitingReady,
    /// The agents are starting; one that dies now is restarted at once, or stops the mission.
    AwaitingStart,
    /// The mission runs, between ticks.
    Running,
    /// A tick's faults are being played: `playing` waits for its outcome, `rest` come next.
    Playing {
        tick: u32,
        playing: Option<FaultEvent>,
        rest: VecDeque<FaultEvent>,
    },
    /// A tick's faults were played; the look that follows comes before `go`.
    AwaitingLook { tick: u32 },
}

/// The launcher's book: every local agent's slot, the fault schedule, the restart rules, what
/// was played and heard, and the world's blocks.
pub struct Launcher {
    slots: Vec<AgentSlot>,
    schedule: Vec<FaultEvent>,
    restart: Restart,
    /// Agents of other hosts take part: they may still be there, or come back (the world
    /// decides when every agent is lost).
    remote: bool,
    stage: Stage,
    last_tick: u32,
    /// Why the launcher stopped the mission, the first time it did.
    stop_reason: Option<String>,
    journal: Journal,
    reports: Reports,
    actions: VecDeque<Action>,
}

impl Launcher {
    /// The book of a launch that starts `local` (in slot order) and plays `schedule` on them.
    pub fn new(
        local: Vec<AgentId>,
        schedule: Vec<FaultEvent>,
        restart: Restart,
        remote: bool,
    ) -> Self {
        Launcher {
            slots: local.into_iter().map(AgentSlot::new).collect(),
            schedule,
            restart,
            remote,
            stage: Stage::AwaitingReady,
            last_tick: 0,
            stop_reason: None,
            journal: Journal::default(),
            reports: Reports::default(),
            actions: VecDeque::new(),
        }
    }

    /// Whether the world must wait for `go` before every tick: faults are played, or agents
    /// may be restarted.
    pub fn supervised(&self) -> bool {
        !self.schedule.is_empty() || self.restart.any()
    }

    /// Whether the world said it was ready: it had the mission's name, so what the mission
    /// leaves is this launch's to remove.
    pub fn world_was_ready(&self) -> bool {
        self.stage != Stage::AwaitingReady
    }

    /// Take in what the loop saw; the book's answer is in [`Self::poll_action`].
    pub fn handle(&mut self, event: Event, now: Instant) {
        match event {
            Event::Ready => self.ready(),
            Event::Started => self.started(),
            Event::Tick(tick) => self.tick(tick),
            Event::Lost {
                agent,
                tick,
                how,
                exit,
            } => self.lost(
                Heard {
                    agent,
                    tick,
                    how,
                    at: now,
                },
                exit,
            ),
            Event::Rejoined {
                agent,
                tick,
                recovered,
            } => self.rejoined(agent, tick, recovered),
            Event::Progress(p) => self.actions.push_back(Action::Progress(p)),
            Event::Block(kind, text) => self.reports.take(kind, text),
            Event::Timer => {}
            Event::Looked(exits) => return self.looked(exits),
            Event::Played(outcome) => return self.played(outcome, now),
        }
        // After whatever the world said, or a quiet while: a look at the agent processes (a
        // tick's look comes after its faults).
        if self.between_ticks() {
            self.actions.push_back(Action::Look);
        }
    }

    /// The next thing to do, if any.
    #[must_use]
    pub fn poll_action(&mut self) -> Option<Action> {
        self.actions.pop_front()
    }

    /// The mission has started: deaths are losses the world reports, no longer the launcher's
    /// to restart at once.
    fn mission_started(&self) -> bool {
        !matches!(self.stage, Stage::AwaitingReady | Stage::AwaitingStart)
    }

    fn between_ticks(&self) -> bool {
        !matches!(
            self.stage,
            Stage::Playing { .. } | Stage::AwaitingLook { .. }
        )
    }

    fn slot_of(&self, agent: AgentId) -> Option<usize> {
        self.slots.iter().position(|s| s.id == agent)
    }

    fn tell(&mut self, line: LauncherLine) {
        self.actions.push_back(Action::Tell(line));
    }

    fn ready(&mut self) {
        if self.stage != Stage::AwaitingReady {
            return;
        }
        for s in &self.slots {
            self.actions.push_back(Action::Spawn {
                agent: s.id,
                from: 0,
            });
        }
        self.actions.push_back(Action::Mark("spawned"));
        self.stage = Stage::AwaitingStart;
    }

    fn started(&mut self) {
        for s in &mut self.slots {
            s.joined = true;
        }
        if !self.mission_started() {
            self.stage = Stage::Running;
        }
    }

    fn rejoined(&mut self, agent: AgentId, tick: u32, recovered: u32) {
        if let Some(i) = self.slot_of(agent) {
            self.slots[i].lost = false;
            self.slots[i].joined = true;
        }
        self.journal.rejoins.push((agent, tick, recovered));
    }

    fn lost(&mut self, heard: Heard, exit: Option<ExitStatus>) {
        let (agent, tick) = (heard.agent, heard.tick);
        info!(%agent, tick, how = heard.how, "the world lost an agent");
        self.journal.losses.push(heard);
        if let Some(i) = self.slot_of(agent) {
            self.slots[i].lost = true;
            self.after_loss(i, tick, exit);
        }
    }

    /// Apply slot `i`'s restart rule to its loss in `tick`.
    fn after_loss(&mut self, i: usize, tick: u32, exit: Option<ExitStatus>) {
        let rule = self.restart.rule(self.slots[i].id);
        match self.slots[i].lost(&rule, tick, exit) {
            AfterLoss::Stays => {}
            AfterLoss::NoRestartLeft => {
                warn!(agent = %self.slots[i].id, max = rule.max, "lost again: no restart left");
            }
            AfterLoss::RestartAt { kill_first, .. } => {
                if kill_first {
                    self.actions.push_back(Action::Kill(self.slots[i].id));
                }
            }
        }
    }
}

// ---- a tick: its faults, the look after them, and `go` -------------------------------------

impl Launcher {
    fn tick(&mut self, tick: u32) {
        self.last_tick = tick;
        let rest = self
            .schedule
            .iter()
            .filter(|e| e.tick == tick)
            .copied()
            .collect();
        self.stage = Stage::Playing {
            tick,
            playing: None,
            rest,
        };
        self.play_next();
    }

    /// Ask for the next fault of the tick to be played, or, when none is left, for the look
    /// before `go`.
    fn play_next(&mut self) {
        let Stage::Playing {
            tick,
            playing,
            rest,
        } = &mut self.stage
        else {
            return;
        };
        let tick = *tick;
        while let Some(fault) = rest.pop_front() {
            let Some(i) = self.slots.iter().position(|s| s.id == fault.agent) else {
                continue;
            };
            let signal = match fault.kind {
                FaultKind::Kill => Some(Signal::Kill),
                FaultKind::Stop => Some(Signal::Stop),
                FaultKind::Continue if self.slots[i].stopped => Some(Signal::Continue),
                // Played by the agent itself (told at its start), or nothing to continue:
                // the outcome says whether its process runs.
                FaultKind::Continue | FaultKind::Crash | FaultKind::Silence => None,
            };
            *playing = Some(fault);
            self.actions.push_back(Action::Play {
                agent: fault.agent,
                signal,
            });
            return;
        }
        self.stage = Stage::AwaitingLook { tick };
        self.actions.push_back(Action::Look);
    }

    fn played(&mut self, outcome: Outcome, now: Instant) {
        let Stage::Playing { playing, .. } = &mut self.stage else {
            warn!("an outcome of a fault while none is played: ignored");
            return;
        };
        let Some(fault) = playing.take() else {
            warn!("an outcome of a fault while none is played: ignored");
            return;
        };
        let Some(i) = self.slot_of(fault.agent) else {
            return self.play_next();
        };
        let slot = &mut self.slots[i];
        let (executed, note) = match outcome {
            Outcome::NotRunning => (false, "the agent's process was not running".to_owned()),
            Outcome::Failed(why) => (false, why),
            Outcome::Done => match fault.kind {
                FaultKind::Continue if !slot.stopped => (
                    false,
                    "the agent was not stopped (restarted since?)".to_owned(),
                ),
                FaultKind::Kill | FaultKind::Continue => {
                    slot.stopped = false;
                    (true, String::new())
                }
                FaultKind::Stop => {
                    slot.stopped = true;
                    (true, String::new())
                }
                FaultKind::Crash | FaultKind::Silence => (true, String::new()),
            },
        };
        info!(agent = %fault.agent, tick = fault.tick, kind = fault.kind.name(), executed, "fault");
        self.journal.faults.push(Played {
            fault,
            executed,
            note,
            at: now,
        });
        self.play_next();
    }

    /// What the loop saw exit: the world hears of each at once (`died`). Before the start, a
    /// dead agent is restarted at once by its rule, or the mission is stopped; after it, a
    /// restarted process that died before it joined is a loss the world will not report (it
    /// never had it), so its rule applies here.
    fn looked(&mut self, exits: Vec<Exit>) {
        let mut stopped = None;
        for e in exits {
            let Some(i) = self.slot_of(e.agent) else {
                continue;
            };
            self.tell(LauncherLine::Died(e.agent, e.pid));
            if !self.mission_started() {
                if let Some(why) = self.died_early(i, e.status) {
                    self.tell(LauncherLine::Stop(why.clone()));
                    stopped = Some(why);
                }
            } else if !self.slots[i].joined && self.slots[i].restart_at.is_none() {
                warn!(agent = %e.agent, status = %e.status, "a restarted agent died before it joined");
                self.after_loss(i, self.last_tick, Some(e.status));
            }
        }
        self.stop_reason = self.stop_reason.take().or(stopped);
        if let Stage::AwaitingLook { tick } = self.stage {
            self.go(tick);
        }
    }

    /// Slot `i` died with `status` before the mission started: restart it, or say why the
    /// mission must stop.
    fn died_early(&mut self, i: usize, status: ExitStatus) -> Option<String> {
        let id = self.slots[i].id;
        let why = match self.slots[i].died_early(&self.restart.rule(id), status) {
            EarlyDeath::Restart => {
                warn!(agent = %id, %status, "died before the mission started: restarting it");
                self.actions.push_back(Action::Spawn { agent: id, from: 0 });
                return None;
            }
            EarlyDeath::NoRestartLeft => " and has no restart left",
            EarlyDeath::NotCovered => "; no restart policy covers it (see --restart)",
        };
        Some(format!(
            "{id} died before the mission started ({status}){why}"
        ))
    }

    /// The tick's faults were played and the world knows of the deaths: restart the agents due
    /// now, and let the tick begin, or stop the mission if no agent is left or coming back.
    fn go(&mut self, tick: u32) {
        let mut restarted = Vec::new();
        for s in &mut self.slots {
            if s.restart_due(tick) {
                info!(agent = %s.id, tick, restarts = s.restarts, "restarting");
                self.actions.push_back(Action::Spawn {
                    agent: s.id,
                    from: tick,
                });
                self.journal.restarts.push((s.id, tick));
                restarted.push(s.id);
            }
        }
        let none_back = self.slots.iter().all(AgentSlot::gone);
        // Agents of other hosts may still be there, or come back: the world decides.
        if none_back
            && restarted.is_empty()
            && !self.slots.is_empty()
            && !self.remote
            && self.stop_reason.is_none()
        {
            let why = "every agent was lost and none will be restarted";
            self.tell(LauncherLine::Stop(why.into()));
            self.stop_reason = Some(why.into());
        } else {
            self.tell(LauncherLine::Go(tick, restarted));
        }
        self.stage = Stage::Running;
        self.actions.push_back(Action::Look);
    }
}

// ---- the end -------------------------------------------------------------------------------

impl Launcher {
    /// The agents whose process is stopped: they cannot hear the end of the mission.
    pub fn stopped_agents(&self) -> Vec<AgentId> {
        self.slots
            .iter()
            .filter(|s| s.stopped)
            .map(|s| s.id)
            .collect()
    }

    /// The mission's result from what the world sent, with the journal of faults written into
    /// its reports when the mission was supervised. A world that failed without its final
    /// report (killed) leaves its last partial one, which then says so in `degraded`. Without a
    /// report, the error says why: the launcher's reason if it stopped the mission, a world
    /// that refused to start (exit code 2: bad input, a name in use; it said why), else the
    /// world's `status`.
    pub fn finish(
        self,
        params: &Params,
        mission: &str,
        status: ExitStatus,
    ) -> Result<Collected, IpcError> {
        let journal = self.supervised().then_some(&self.journal);
        let died =
            (self.reports.final_report.is_none() && !status.success()).then(|| world_died(status));
        match collect(self.reports, journal, params, died.as_deref())? {
            Some(got) => Ok(got),
            None => Err(match self.stop_reason {
                Some(why) => IpcError::Stopped(format!("mission {mission} stopped: {why}")),
                None if status.code() == Some(2) => IpcError::WorldRefused {
                    name: mission.to_owned(),
                    status,
                },
                None => IpcError::WorldFailed {
                    name: mission.to_owned(),
                    status,
                },
            }),
        }
    }
}

/// How the world's process ended, for a report it could not finish: `the world process died,
/// signal 9 (SIGKILL)`.
fn world_died(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status.signal() {
        Some(sig) => {
            let name = nix::sys::signal::Signal::try_from(sig)
                .map(|s| format!(" ({s})"))
                .unwrap_or_default();
            format!("the world process died, signal {sig}{name}")
        }
        None => format!("the world process failed ({status})"),
    }
}

#[cfg(test)]
#[path = "book_tests.rs"]
mod tests;
