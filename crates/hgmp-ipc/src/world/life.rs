//! The world process's life as a state machine, sans-IO: from its services made to its report.
//! `serve` (serve.rs) asks for the next [`Step`], carries it out and hands back how it went;
//! the life decides what comes next (the launcher told, the agents told to leave after a
//! failure, what the world's books add to the report). No port, process or clock in here.
//!
//! Stages: awaiting the joins, starting, running, leaving (the agents let go), done; a failure
//! in any of the first three leads to leaving, with the report of the ticks run, if any.

use super::{Loss, Miss};
use crate::error::IpcError;
use crate::supervise::WorldLine;
use hgmp_model::faults::Cut;
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Report;
use hgmp_model::world::{Noticed, World};
use std::collections::VecDeque;
use tracing::{info, warn};

/// What the life asks `serve` to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Print a line for the launcher.
    Say(WorldLine),
    /// A timings mark.
    Mark(&'static str),
    /// Wait for every agent's JOIN; answer `Joined`.
    AwaitJoins,
    /// Publish the start; answer `Started`.
    Start,
    /// Run the engine's tick loop; answer `Ran`.
    Run,
    /// Tell the agents to leave rather than wait for a world that is gone.
    Abort { tick: u32 },
    /// Take the world's books (with the losses the model has not heard of yet, after a
    /// failure), let the agents go, remove the mission's files; then conclude.
    Leave { unreported: bool },
}

/// How a step went.
#[derive(Debug)]
pub enum Event {
    Joined(Result<(), IpcError>),
    Started(Result<(), IpcError>),
    /// The tick loop ended at `tick`: with the mission's report, or why it stopped.
    Ran {
        result: Result<Box<Report>, IpcError>,
        tick: u32,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    AwaitingJoins,
    Starting,
    Running,
    Leaving,
}

/// What the world's transport recorded of its agents, taken when they are let go.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Books {
    /// Losses the model has not heard of (the one that ended the run, say), and how the world
    /// noticed each.
    pub unreported: Vec<(AgentId, Noticed)>,
    pub misses: Vec<Miss>,
    pub losses: Vec<Loss>,
    pub unanswered: Vec<(AgentId, u32)>,
    /// The fault plan's replacements that did not join in time: (agent, tick).
    pub late: Vec<(AgentId, u32)>,
    /// The messages refused outside the model, and from whom.
    pub refused: super::Refused,
    /// How many of them the engine had counted into the report at the mission's end.
    pub refused_in_report: u32,
}

/// The mission's report, and why it stopped before its end (then marked incomplete).
#[derive(Debug)]
pub struct Ended {
    pub report: Report,
    pub failure: Option<IpcError>,
}

/// The world process's life.
#[derive(Debug)]
pub struct Life {
    /// Started by a launcher: it is told `ready` and `started`.
    launched: bool,
    stage: Stage,
    /// How the run went, once it ended.
    ran: Option<Result<Report, IpcError>>,
    steps: VecDeque<Step>,
}

impl Life {
    /// The life of a world whose services exist and whose mission file is written.
    pub fn new(launched: bool) -> Self {
        let mut life = Life {
            launched,
            stage: Stage::AwaitingJoins,
            ran: None,
            steps: VecDeque::new(),
        };
        life.say(WorldLine::Ready);
        life.steps.push_back(Step::AwaitJoins);
        life
    }

    /// The next step, if any (none after `Leave`: then [`Self::conclude`]).
    #[must_use]
    pub fn poll_step(&mut self) -> Option<Step> {
        self.steps.pop_front()
    }

    fn say(&mut self, line: WorldLine) {
        if self.launched {
            self.steps.push_back(Step::Say(line));
        }
    }

    pub fn handle(&mut self, event: Event) {
        let expected = match &event {
            Event::Joined(_) => Stage::AwaitingJoins,
            Event::Started(_) => Stage::Starting,
            Event::Ran { .. } => Stage::Running,
        };
        if self.stage != expected {
            warn!(stage = ?self.stage, ?event, "a step's answer out of turn: ignored");
            return;
        }
        match event {
            Event::Joined(Ok(())) => {
                self.steps.push_back(Step::Mark("joined"));
                self.say(WorldLine::Started);
                self.steps.push_back(Step::Start);
                self.stage = Stage::Starting;
            }
            Event::Started(Ok(())) => {
                self.steps.push_back(Step::Run);
                self.stage = Stage::Running;
            }
            Event::Ran {
                result: Ok(report), ..
            } => self.leave(Ok(*report), None),
            Event::Joined(Err(e)) | Event::Started(Err(e)) => self.leave(Err(e), Some(0)),
            Event::Ran {
                result: Err(e),
                tick,
            } => self.leave(Err(e), Some(tick)),
        }
    }

    /// The mission ended (`abort_at`: failed, at that tick): let the agents go.
    fn leave(&mut self, ran: Result<Report, IpcError>, abort_at: Option<u32>) {
        if let Some(tick) = abort_at {
            self.steps.push_back(Step::Abort { tick });
        }
        self.steps.push_back(Step::Leave {
            unreported: abort_at.is_some(),
        });
        self.ran = Some(ran);
        self.stage = Stage::Leaving;
    }

    /// The mission's report from how the run went, the model and the world's books: an
    /// interrupted mission gives what was measured so far, marked incomplete (the model first
    /// hears of the losses it missed); one that ran no tick gives its error instead.
    pub fn conclude(self, world: &mut World, books: &Books) -> Result<Ended, IpcError> {
        let Some(ran) = self.ran else {
            return Err(IpcError::Stopped(format!(
                "the world's life was concluded in stage {:?}, before its mission ran",
                self.stage
            )));
        };
        let (mut report, failure) = match ran {
            // Refusals counted after the engine's count (while the agents were let go: a
            // hostile sender does not stop with the mission) join it, so that the report's
            // count and its `degraded` line, made from the books, say the same.
            Ok(mut r) => {
                r.mission.invalid_messages = (r.mission.invalid_messages)
                    .saturating_sub(books.refused_in_report)
                    .saturating_add(books.refused.total());
                (r, None)
            }
            // Nothing ran: no report to keep.
            Err(e) if world.tick() == 0 => return Err(e),
            Err(e) => {
                warn!(tick = world.tick(), "mission interrupted: {e}");
                for &(id, noticed) in &books.unreported {
                    world.handle_agent_lost_as(id, Cut::End, noticed);
                }
                let mut r = world.report();
                // What the engine adds at a mission's end.
                r.mission.invalid_messages += books.refused.total();
                r.complete = false;
                (r, Some(e))
            }
        };
        add_books(
            &mut report,
            books,
            failure.as_ref().map(|e| (world.tick(), e)),
        );
        info!(
            gathered = report.mission.gathered,
            ticks = report.mission.ticks,
            complete = report.complete,
            "mission ended"
        );
        Ok(Ended { report, failure })
    }
}

/// What the world saw and the plan did not say goes into the report's `degraded` lines
/// (`failure`: why it stopped, after how many ticks); the model's own books have every loss and
/// rejoin, planned or not, in `faults`.
fn add_books(report: &mut Report, books: &Books, failure: Option<(u32, &IpcError)>) {
    report.degraded = crate::degraded::reasons(
        failure.map(|(tick, e)| (tick, e.to_string())),
        &books.losses,
        &books.misses,
        &books.unanswered,
        &report.faults.recoveries,
        &books.refused,
    );
    report
        .degraded
        .extend(crate::degraded::late_lines(&books.late));
}

#[cfg(test)]
#[path = "life_tests.rs"]
mod tests;
