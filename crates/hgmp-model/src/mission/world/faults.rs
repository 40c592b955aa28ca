//! Agents lost, absent and taken back: the faults of a plan as the world plays them, returning
//! a lost agent's tasks, recovery windows for a lost gatherer's assigned tasks, rejoins with the
//! tasks handed back, and the report's `faults` (docs/model.md, "Faults").

use super::*;
use crate::mission::fault_plan::{Cause, Change, Played};
use crate::mission::faults::{Cut, FaultKind};
use crate::mission::metrics::{Detection, FaultRecord, Recovery};

/// How the world came to know that it lost an agent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Noticed {
    /// A fault of the plan: the world marks the loss at its tick, whatever the process did.
    Plan,
    /// The runtime's dead-node detection (iceoryx2).
    DeadNode,
    /// Its process exited (the launcher or the kernel said so).
    Exited,
    /// It missed phase deadlines in a row.
    Deadline,
    /// The runtime said so, without saying how.
    Runtime,
}

impl Noticed {
    pub const ALL: [Noticed; 5] = [
        Noticed::Plan,
        Noticed::DeadNode,
        Noticed::Exited,
        Noticed::Deadline,
        Noticed::Runtime,
    ];

    /// The report's `how` of a detection.
    pub fn name(self) -> &'static str {
        match self {
            Noticed::Plan => "plan",
            Noticed::DeadNode => "dead-node",
            Noticed::Exited => "exited",
            Noticed::Deadline => "deadline",
            Noticed::Runtime => "runtime",
        }
    }

    pub fn from_name(name: &str) -> Option<Noticed> {
        Self::ALL.into_iter().find(|n| n.name() == name)
    }
}

/// Something that happened to an agent in a tick, in the order it happened (for recordings:
/// what a re-simulation must play again).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum TickEvent {
    /// A fault of the plan, a restart by rule, or the end of an absence.
    Played(Played),
    /// The runtime lost the agent without a fault of the plan: before the tick
    /// (`Cut::Observe`) or during it.
    Lost {
        agent: AgentId,
        cut: Cut,
        noticed: Noticed,
    },
    /// A lost agent took part again from the start of this tick with a fresh state, by its
    /// restart rule (`restarted`) or by itself, without a fault of the plan.
    Rejoined { agent: AgentId, restarted: bool },
    /// It did not answer phase `phase` in time: its message of that phase was not used.
    Missed { agent: AgentId, phase: u8 },
    /// Gatherer `gatherer`, lost during this tick's negotiation (a `Lost` of it follows),
    /// answered the first `requests` of hunter `hunter`'s requests of the tick and none after;
    /// a hunter no such event names had every request it made answered.
    Answered {
        gatherer: AgentId,
        hunter: AgentId,
        requests: u32,
    },
}

impl World {
    /// Play what a fault plan did at the start of this tick (call before phase 1, in the
    /// plan's order): the fault is recorded, and its change made. A loss during the tick
    /// (`Change::Lost` with a cut after `Observe`) is the caller's to make when the tick's
    /// phases are over (`handle_agent_lost_as` with `Noticed::Plan`): its cut is returned.
    pub fn play(&mut self, p: &Played) -> Option<Cut> {
        self.start_log().events.push(TickEvent::Played(*p));
        if let Cause::Fault(f) = &p.cause {
            self.fault_log.events.push(FaultRecord {
                tick: self.tick,
                kind: f.kind.name().to_owned(),
                agent: p.agent.to_string(),
                executed: p.outcome.is_ok(),
                note: p
                    .outcome
                    .err()
                    .map_or(String::new(), |s| s.note().to_owned()),
            });
            if p.outcome.is_ok() && !matches!(f.kind, FaultKind::Continue | FaultKind::Rejoin) {
                self.fault_log.injected += 1;
            }
        }
        match p.change()? {
            Change::Lost(Cut::Observe) => {
                self.lose(p.agent, Noticed::Plan);
            }
            Change::Lost(cut) => return Some(cut),
            Change::Absent => self.set_absent(p.agent, true),
            Change::Back => self.set_absent(p.agent, false),
            Change::Rejoined => {
                let _ = self.rejoin(p.agent, true);
            }
        }
        None
    }

    fn set_absent(&mut self, id: AgentId, absent: bool) {
        if let Some(i) = self.slot(id)
            && self.bodies[i].alive
        {
            self.bodies[i].absent = absent;
        }
    }

    /// The runtime lost an agent (it died or stopped answering): as [`Self::handle_agent_lost_as`]
    /// during the tick, noticed by the runtime.
    pub fn handle_agent_lost(&mut self, id: AgentId) -> Vec<TaskId> {
        self.handle_agent_lost_as(id, Cut::End, Noticed::Runtime)
    }

    /// The runtime lost an agent, noticed so, having stopped taking part at `cut` of this tick
    /// (recorded for a re-simulation; `Noticed::Plan`: a planned loss during the tick, whose
    /// fault [`Self::play`] recorded already). It is offered nothing and moves no more; the task
    /// a hunter held and a generalist's claim go back to `hidden` at once (SPEC section 8). A
    /// gatherer's assigned tasks wait `recovery_window` ticks for it to rejoin, then go back to
    /// `hidden` too (at once with a window of 0). Returns the tasks returned now. Calling it
    /// again does nothing.
    pub fn handle_agent_lost_as(&mut self, id: AgentId, cut: Cut, noticed: Noticed) -> Vec<TaskId> {
        if self.is_lost(id) || self.slot(id).is_none() {
            return Vec::new();
        }
        if noticed != Noticed::Plan {
            self.start_log().events.push(TickEvent::Lost {
                agent: id,
                cut,
                noticed,
            });
        }
        self.lose(id, noticed)
    }

    fn lose(&mut self, id: AgentId, noticed: Noticed) -> Vec<TaskId> {
        let Some(i) = self.slot(id) else {
            return Vec::new();
        };
        if !self.bodies[i].alive {
            return Vec::new();
        }
        let tick = self.tick;
        self.start_log().lost.push(id);
        self.fault_log.detections.push(Detection {
            agent: id.to_string(),
            tick,
            how: noticed.name().to_owned(),
            after_ticks: (noticed == Noticed::Plan).then_some(0),
        });
        let b = &mut self.bodies[i];
        b.alive = false;
        b.absent = false;
        b.lost_at = Some(tick);
        b.holding = None;
        b.recovered.clear();
        self.mission.agents_lost += 1;
        if id.role == Role::Gatherer && self.params.recovery_window > 0 {
            self.bodies[i].suspended_since = Some(tick);
            return Vec::new();
        }
        self.return_tasks(id)
    }

    /// Every task held by, assigned to or claimed by `id` goes back to `hidden`.
    pub(super) fn return_tasks(&mut self, id: AgentId) -> Vec<TaskId> {
        let mut returned = Vec::new();
        for t in &mut self.tasks {
            let theirs = match t.state {
                TaskState::Held { hunter } => id == AgentId::hunter(hunter),
                TaskState::Assigned { agent } => agent == id,
                _ => false,
            };
            if theirs {
                t.state = TaskState::Hidden;
                returned.push(t.id);
            }
        }
        self.mission.tasks_returned += returned.len() as u32;
        returned
    }

    /// A lost agent is back by itself (resumed after it was given up on): as
    /// [`Self::handle_agent_rejoined_as`], not restarted.
    pub fn handle_agent_rejoined(&mut self, id: AgentId) -> Result<Vec<TaskId>, ProtocolError> {
        self.handle_agent_rejoined_as(id, false)
    }

    /// A lost agent is back without a fault of the plan (`restarted`: by its restart rule after
    /// an unplanned loss; else by itself) with a fresh state, from the next observation on. A
    /// gatherer back within the recovery window gets the tasks still assigned to it in that
    /// observation (`Observation::recovered`). Returns those tasks; refused for an agent that
    /// is not lost.
    pub fn handle_agent_rejoined_as(
        &mut self,
        id: AgentId,
        restarted: bool,
    ) -> Result<Vec<TaskId>, ProtocolError> {
        let back = self.rejoin(id, restarted)?;
        self.start_log().events.push(TickEvent::Rejoined {
            agent: id,
            restarted,
        });
        Ok(back)
    }

    fn rejoin(&mut self, id: AgentId, restarted: bool) -> Result<Vec<TaskId>, ProtocolError> {
        let Some(i) = self.slot(id) else {
            return self
                .refuse(ProtocolError::UnknownAgent {
                    what: "rejoin",
                    agent: id,
                })
                .map(|_| Vec::new());
        };
        if self.bodies[i].alive {
            return self
                .refuse(ProtocolError::NotLost { agent: id })
                .map(|_| Vec::new());
        }
        let recovered: Vec<AssignedTask> = self
            .tasks
            .iter()
            .filter(|t| t.state == TaskState::Assigned { agent: id })
            .map(|t| AssignedTask {
                task: t.id,
                tile: t.tile,
                share: t.share_gatherer,
                agreed_odometer: t.assigned_odometer,
            })
            .collect();
        let tick = self.tick;
        self.fault_log.recoveries.push(Recovery {
            agent: id.to_string(),
            tick,
            how: if restarted { "restart" } else { "rejoin" }.into(),
            tasks_recovered: recovered.len() as u32,
        });
        let b = &mut self.bodies[i];
        b.alive = true;
        b.absent = false;
        b.rejoined_at = Some(tick);
        b.stepped = None;
        b.suspended_since = None;
        b.gathered_last_tick.clear();
        b.recovered = recovered;
        self.mission.agents_rejoined += 1;
        self.mission.tasks_recovered += b.recovered.len() as u32;
        Ok(b.recovered.iter().map(|r| r.task).collect())
    }

    /// The runtime did not get `id`'s message of phase `phase` in time (for recordings).
    pub fn note_missed(&mut self, id: AgentId, phase: u8) {
        self.start_log()
            .events
            .push(TickEvent::Missed { agent: id, phase });
    }

    /// A gatherer lost during this tick's negotiation answered only the first `requests` of
    /// `hunter`'s requests (for recordings: [`TickEvent::Answered`]).
    pub fn note_answered(&mut self, gatherer: AgentId, hunter: AgentId, requests: u32) {
        self.start_log().events.push(TickEvent::Answered {
            gatherer,
            hunter,
            requests,
        });
    }

    /// The report's `faults` so far: every fault played, every loss and rejoin, and the counts.
    pub fn fault_log(&self) -> FaultLog {
        let mut log = self.fault_log.clone();
        log.detected = log.detections.len() as u32;
        log.recovered = log
            .detections
            .iter()
            .filter(|d| {
                log.recoveries
                    .iter()
                    .any(|r| r.agent == d.agent && r.tick > d.tick)
            })
            .count() as u32;
        log
    }

    /// Check the task-state invariant at the end of every tick and count the ticks it fails
    /// (`tasks.invariant_breaks` in the report). Off by default: it costs about 15% of an
    /// in-process mission, which experiments do not pay; `hgmp run` (both transports) and the
    /// world process turn it on.
    pub fn check_every_tick(&mut self, on: bool) {
        self.checking = on;
    }

    /// Whether the runtime reported `id` lost and it has not rejoined.
    pub fn is_lost(&self, id: AgentId) -> bool {
        self.slot(id).is_some_and(|i| !self.bodies[i].alive)
    }

    /// Lost gatherers whose recovery window ends this tick: their tasks go back to `hidden`.
    pub(super) fn expire_windows(&mut self) {
        let (tick, window) = (self.tick, self.params.recovery_window);
        let expired: Vec<AgentId> = self
            .bodies
            .iter_mut()
            .filter(|b| b.suspended_since.is_some_and(|t| tick >= t + window))
            .map(|b| {
                b.suspended_since = None;
                b.id
            })
            .collect();
        for id in expired {
            self.return_tasks(id);
        }
    }
}
