//! The launcher's book, sans-IO: the state machine behind `hgmp run`. The launcher's loop
//! (`launch/mod.rs`) tells it what the world said and what it saw of the agent processes
//! ([`Event`]); the book decides, by the fault plan (`hgmp_model::fault_plan`: the schedule and
//! the `[restart]` rules, the same the in-process engine plays) and answers with what to do
//! ([`Action`]: start, signal or kill a process, look at them all, write a line to the world).
//! No process, pipe or clock in here: times come with the events.
//!
//! Call order: [`Launcher::handle`] an event, then [`Launcher::poll_action`] until it gives
//! none, handing each action's answer (`Look`, `Play`) back to `handle` before the next poll.
//! A tick's signals are sent one at a time, in the plan's order; then the processes are looked
//! at, so that the world hears of the deaths they caused before what the plan did (`played`
//! lines) and its `go`.

pub use super::events::{Action, Event, Exit, Outcome, Signal};
use super::journal::{Delivered, Heard, Journal};
use super::reports::{Collected, Reports, collect};
use super::slot::{AgentSlot, EarlyDeath, wants_restart};
use crate::error::IpcError;
use crate::supervise::LauncherLine;
use hgmp_config::faults::Restart;
use hgmp_model::fault_plan::{Change, FaultPlan, Played};
use hgmp_model::faults::{Cut, FaultKind};
use hgmp_model::messages::AgentId;
use hgmp_model::params::Params;
use std::collections::VecDeque;
use std::process::ExitStatus;
use std::time::Instant;
use tracing::{info, warn};

/// Where the launch stands.
#[derive(Clone, Debug, PartialEq)]
enum Stage {
    /// The world is starting; its agents start when it is ready.
    AwaitingReady,
    /// The agents are starting; one that dies now is restarted at once, or stops the mission.
    AwaitingStart,
    /// The mission runs, between ticks.
    Running,
    /// A tick's signals are being sent: `playing` waits for its outcome (since `at`), `rest`
    /// come next, `done` were played.
    Playing {
        tick: u32,
        playing: Option<(Played, Instant)>,
        rest: VecDeque<Played>,
        done: Vec<Played>,
    },
    /// A tick's signals were sent; the look that follows comes before what the plan did is
    /// told, and `go`.
    AwaitingLook { tick: u32, played: Vec<Played> },
}

/// The launcher's book: every local agent's slot, the fault plan, the restart rules, what was
/// played and heard, and the world's blocks.
pub struct Launcher {
    slots: Vec<AgentSlot>,
    plan: FaultPlan,
    /// For the restarts before the start, and how a process's end counts for its rule.
    restart: Restart,
    /// Agents of other hosts take part: they may still be there, or come back (the world
    /// decides when every agent is lost).
    remote: bool,
    stage: Stage,
    last_tick: u32,
    /// Why the launcher stopped the mission, the first time it did.
    stop_reason: Option<String>,
    /// An agent was lost without the plan: a team lost by plan alone plays on to the mission's
    /// end, as the in-process engine plays it.
    unplanned_loss: bool,
    journal: Journal,
    reports: Reports,
    actions: VecDeque<Action>,
}

impl Launcher {
    /// The book of a launch that starts `local` (in slot order) and plays `plan` on them
    /// (`restart`: the rules the plan was made with).
    pub fn new(local: Vec<AgentId>, plan: FaultPlan, restart: Restart, remote: bool) -> Self {
        Launcher {
            slots: local.into_iter().map(AgentSlot::new).collect(),
            plan,
            restart,
            remote,
            stage: Stage::AwaitingReady,
            last_tick: 0,
            stop_reason: None,
            unplanned_loss: false,
            journal: Journal::default(),
            reports: Reports::default(),
            actions: VecDeque::new(),
        }
    }

    /// Whether the world must wait for `go` before every tick: faults are played, or agents
    /// may be restarted.
    pub fn supervised(&self) -> bool {
        !self.plan.is_empty() || self.restart.any()
    }

    /// A start of `agent` for tick `from`, with what its process plays itself.
    fn spawn(&self, agent: AgentId, from: u32) -> Action {
        Action::Spawn {
            agent,
            from,
            plays: self.plan.self_played(agent, from),
        }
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
            Event::Tick(tick) => self.tick(tick, now),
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
        for i in 0..self.slots.len() {
            let spawn = self.spawn(self.slots[i].id, 0);
            self.actions.push_back(spawn);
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
        self.plan.rejoined(agent);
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

    /// Slot `i` was lost in `tick` without the plan: its rule decides, by how its process
    /// ended (`exit`; none: still there), whether the plan restarts it. A process still there
    /// (stopped, hung) is killed at once, so that it can never come back as a twin.
    fn after_loss(&mut self, i: usize, tick: u32, exit: Option<ExitStatus>) {
        self.unplanned_loss = true;
        let id = self.slots[i].id;
        let restart = wants_restart(self.restart.rule(id).mode, exit);
        self.plan.lost(id, tick, restart);
        if restart && exit.is_none() {
            self.slots[i].stopped = false;
            self.actions.push_back(Action::Kill(id));
        }
    }
}

// ---- a tick: its faults, the look after them, and `go` -------------------------------------

impl Launcher {
    fn tick(&mut self, tick: u32, now: Instant) {
        self.last_tick = tick;
        let rest = self.plan.begin_tick(tick).into();
        self.stage = Stage::Playing {
            tick,
            playing: None,
            rest,
            done: Vec::new(),
        };
        self.play_next(now);
    }

    /// The signal that makes what `p` did happen to its agent's process, if one does: a
    /// crash, a silence and the absences are played by the process itself (told at its start),
    /// a kill during a tick by the world.
    fn signal_of(&self, p: &Played) -> Option<Signal> {
        let fault = p.fault()?;
        let stopped = self.slot_of(p.agent).is_some_and(|i| self.slots[i].stopped);
        match (fault.kind, p.change()?) {
            (FaultKind::Kill, Change::Lost(Cut::Observe)) => Some(Signal::Kill),
            // A stopped process cannot abort itself.
            (FaultKind::Crash, Change::Lost(_)) if stopped => Some(Signal::Kill),
            (FaultKind::Stop, Change::Absent) => Some(Signal::Stop),
            (FaultKind::Continue, Change::Back) => Some(Signal::Continue),
            _ => None,
        }
    }

    /// Ask for the next signal of the tick, or, when none is left, for the look before `go`.
    fn play_next(&mut self, now: Instant) {
        loop {
            let Stage::Playing { rest, .. } = &mut self.stage else {
                return;
            };
            let Some(p) = rest.pop_front() else {
                break;
            };
            let signal = self.signal_of(&p);
            let local = self.slot_of(p.agent).is_some();
            let Stage::Playing { playing, done, .. } = &mut self.stage else {
                return;
            };
            if signal.is_some() && local {
                *playing = Some((p, now));
                self.actions.push_back(Action::Play {
                    agent: p.agent,
                    signal,
                });
                return;
            }
            done.push(p);
        }
        if let Stage::Playing { tick, done, .. } = &mut self.stage {
            let (tick, played) = (*tick, std::mem::take(done));
            self.stage = Stage::AwaitingLook { tick, played };
            self.actions.push_back(Action::Look);
        }
    }

    fn played(&mut self, outcome: Outcome, now: Instant) {
        let Stage::Playing { playing, .. } = &mut self.stage else {
            warn!("an outcome of a fault while none is played: ignored");
            return;
        };
        let Some((p, asked)) = playing.take() else {
            warn!("an outcome of a fault while none is played: ignored");
            return;
        };
        let signal = self.signal_of(&p);
        let (sent, note) = match outcome {
            Outcome::NotRunning => (false, "the agent's process was not running".to_owned()),
            Outcome::Failed(why) => (false, why),
            Outcome::Done => (true, String::new()),
        };
        if let Some(i) = self.slot_of(p.agent) {
            match signal {
                Some(Signal::Stop) => self.slots[i].stopped = sent,
                Some(Signal::Kill | Signal::Continue) => self.slots[i].stopped = false,
                None => {}
            }
        }
        if !sent {
            // The model has the fault anyway (the world marks it at its tick).
            warn!(agent = %p.agent, tick = p.tick, "the fault's signal was not sent: {note}");
        }
        info!(agent = %p.agent, tick = p.tick, ?signal, sent, "fault");
        self.journal.delivered.push(Delivered {
            played: p,
            sent,
            note,
            took: now.saturating_duration_since(asked),
        });
        if let Stage::Playing { done, .. } = &mut self.stage {
            done.push(p);
        }
        self.play_next(now);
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
            } else if !self.slots[i].joined && !self.slots[i].lost {
                warn!(agent = %e.agent, status = %e.status, "a restarted agent died before it joined");
                self.slots[i].lost = true;
                self.after_loss(i, self.last_tick, Some(e.status));
            }
        }
        self.stop_reason = self.stop_reason.take().or(stopped);
        if let Stage::AwaitingLook { tick, played } = &mut self.stage {
            let (tick, played) = (*tick, std::mem::take(played));
            self.go(tick, played);
        }
    }

    /// Slot `i` died with `status` before the mission started: restart it, or say why the
    /// mission must stop.
    fn died_early(&mut self, i: usize, status: ExitStatus) -> Option<String> {
        let id = self.slots[i].id;
        let why = match self.slots[i].died_early(&self.restart.rule(id), status) {
            EarlyDeath::Restart => {
                warn!(agent = %id, %status, "died before the mission started: restarting it");
                let spawn = self.spawn(id, 0);
                self.actions.push_back(spawn);
                return None;
            }
            EarlyDeath::NoRestartLeft => " and has no restart left",
            EarlyDeath::NotCovered => "; no restart policy covers it (see --restart)",
        };
        Some(format!(
            "{id} died before the mission started ({status}){why}"
        ))
    }

    /// The tick's signals were sent and the world knows of the deaths: start the agents the
    /// plan has rejoin now (whatever is left of an old process killed first), tell the world
    /// what the plan did, and let the tick begin; or stop the mission if no agent is left or
    /// coming back after a loss the plan did not make.
    fn go(&mut self, tick: u32, played: Vec<Played>) {
        let mut restarted = Vec::new();
        for p in &played {
            let Some(i) = self.slot_of(p.agent) else {
                continue;
            };
            match p.change() {
                Some(Change::Lost(_)) => self.slots[i].lost = true,
                Some(Change::Rejoined) => {
                    info!(agent = %p.agent, tick, "restarting");
                    self.actions.push_back(Action::Kill(p.agent));
                    let spawn = self.spawn(p.agent, tick);
                    self.actions.push_back(spawn);
                    let s = &mut self.slots[i];
                    s.stopped = false;
                    s.joined = false;
                    s.lost = false;
                    self.journal.restarts.push((p.agent, tick));
                    restarted.push(p.agent);
                }
                _ => {}
            }
        }
        for p in played {
            self.tell(LauncherLine::Played(p));
        }
        let none_back = self
            .slots
            .iter()
            .all(|s| s.lost && !self.plan.coming_back(s.id));
        // Agents of other hosts may still be there, or come back: the world decides.
        if none_back
            && self.unplanned_loss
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

    /// What the launcher did and heard of faults.
    pub fn journal(&self) -> &Journal {
        &self.journal
    }

    /// The mission's result from what the world sent. A world that failed without its final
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
        let died =
            (self.reports.final_report.is_none() && !status.success()).then(|| world_died(status));
        match collect(self.reports, params, died.as_deref())? {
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
