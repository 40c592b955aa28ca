//! A fault schedule played as events of the model (docs/model.md, "Faults"): at the start of
//! every tick, what each fault of that tick does to its agent (lost, absent, back, rejoined)
//! and which lost agents rejoin by their restart rule. A pure state machine with no clock: the
//! in-process engine and the multi-process launcher play the same plan, so a planned fault
//! lands in the same tick, with the same effect, in both.

use crate::ground::ids::AgentId;
use crate::mission::faults::{Cut, FaultEvent, FaultKind};
use serde::Serialize;

/// When a lost agent is started again: one agent's `[restart]` rule, as the model needs it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RejoinRule {
    /// Whether a lost agent is restarted at all.
    pub restart: bool,
    /// Restarts at most.
    pub max: u32,
    /// Ticks from the loss to the first restart, doubled after each restart.
    pub backoff_ticks: u32,
}

impl RejoinRule {
    /// The tick at which an agent lost in `tick` and restarted `restarts` times so far is
    /// started again: the next tick after the backoff, which doubles with every restart. None
    /// if the rule does not restart it (any more).
    pub fn rejoin_tick(&self, tick: u32, restarts: u32) -> Option<u32> {
        if !self.restart || restarts >= self.max {
            return None;
        }
        let backoff = self
            .backoff_ticks
            .saturating_mul(1u32.checked_shl(restarts).unwrap_or(u32::MAX));
        Some(tick.saturating_add(1).saturating_add(backoff))
    }
}

/// What happens to an agent in the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Change {
    /// Lost: its state is gone. Before the tick (`Cut::Observe`) or during it.
    Lost(Cut),
    /// Absent from this tick on: it takes no part and keeps its state.
    Absent,
    /// Back from its absence: it takes part again from this tick, with its state.
    Back,
    /// A fresh agent in its place takes part from this tick on.
    Rejoined,
}

/// Why a fault did nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Skip {
    /// Its agent was lost.
    Lost,
    /// Its agent was absent already (a stop or silence does not add to an absence).
    Absent,
    /// A `continue` of an agent that was not stopped.
    NotStopped,
    /// A `rejoin` of an agent that was not lost.
    NotLost,
    /// The replacement did not join in time (the multi-process runtime only).
    Late,
}

impl Skip {
    pub const ALL: [Skip; 5] = [
        Skip::Lost,
        Skip::Absent,
        Skip::NotStopped,
        Skip::NotLost,
        Skip::Late,
    ];

    /// The report's note.
    pub fn note(self) -> &'static str {
        match self {
            Skip::Lost => "the agent was lost",
            Skip::Absent => "the agent was absent already",
            Skip::NotStopped => "the agent was not stopped",
            Skip::NotLost => "the agent was not lost",
            Skip::Late => "its process did not join in time",
        }
    }

    /// A word for the line protocol and the recording.
    pub fn word(self) -> &'static str {
        match self {
            Skip::Lost => "lost",
            Skip::Absent => "absent",
            Skip::NotStopped => "not-stopped",
            Skip::NotLost => "not-lost",
            Skip::Late => "late",
        }
    }

    pub fn from_word(word: &str) -> Option<Skip> {
        Self::ALL.into_iter().find(|s| s.word() == word)
    }
}

/// What caused a change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Cause {
    /// A fault of the schedule.
    Fault(FaultEvent),
    /// Its restart rule (`[restart]`).
    Restart,
    /// Its absence ran out (a `silence` of that many ticks).
    AbsenceOver,
}

/// One thing the plan did at the start of a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Played {
    pub tick: u32,
    pub agent: AgentId,
    pub cause: Cause,
    pub outcome: Result<Change, Skip>,
}

impl Played {
    /// The fault, if a fault of the schedule caused this.
    pub fn fault(&self) -> Option<&FaultEvent> {
        match &self.cause {
            Cause::Fault(f) => Some(f),
            _ => None,
        }
    }

    pub fn change(&self) -> Option<Change> {
        self.outcome.ok()
    }
}

/// Where an agent stands in the plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Present,
    /// Absent until that tick (none: to the end); `stopped`: by a `stop`, until its `continue`.
    Absent {
        until: Option<u32>,
        stopped: bool,
    },
    /// Lost; started again at that tick, if its rule says so.
    Lost {
        rejoin_at: Option<u32>,
    },
}

#[derive(Clone, Debug, PartialEq, Eq)]
struct Slot {
    agent: AgentId,
    state: State,
    restarts: u32,
    rule: RejoinRule,
}

/// The fault schedule of a mission and where every agent stands in it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaultPlan {
    slots: Vec<Slot>,
    /// By tick (then agent, kind), as `faults::schedule` gives it.
    schedule: Vec<FaultEvent>,
    /// The first event of the schedule not played yet.
    next: usize,
    iterations: u32,
}

impl FaultPlan {
    /// The plan of `schedule` (sorted, as `faults::schedule` gives it) for `team` (in sender
    /// order) over a mission of `iterations` ticks, each agent restarted by `rule`.
    pub fn new(
        team: &[AgentId],
        mut schedule: Vec<FaultEvent>,
        iterations: u32,
        rule: impl Fn(AgentId) -> RejoinRule,
    ) -> Self {
        schedule.sort();
        let slots = team
            .iter()
            .map(|&agent| Slot {
                agent,
                state: State::Present,
                restarts: 0,
                rule: rule(agent),
            })
            .collect();
        FaultPlan {
            slots,
            schedule,
            next: 0,
            iterations,
        }
    }

    /// Whether the plan can change anything: it has faults, or restarts agents.
    pub fn is_empty(&self) -> bool {
        self.schedule.is_empty() && self.slots.iter().all(|s| !s.rule.restart)
    }

    /// The schedule being played.
    pub fn schedule(&self) -> &[FaultEvent] {
        &self.schedule
    }

    fn slot_mut(&mut self, agent: AgentId) -> Option<&mut Slot> {
        self.slots.iter_mut().find(|s| s.agent == agent)
    }

    /// Whether `agent` is stopped by a `stop` (its process, if it has one, is SIGSTOPped).
    pub fn stopped(&self, agent: AgentId) -> bool {
        self.slots
            .iter()
            .any(|s| s.agent == agent && matches!(s.state, State::Absent { stopped: true, .. }))
    }

    /// Play the start of tick `tick` (ticks in order, each once): the faults of the tick in
    /// the schedule's order, then the absences that run out, then the restarts due.
    pub fn begin_tick(&mut self, tick: u32) -> Vec<Played> {
        let mut out = Vec::new();
        while let Some(&fault) = self.schedule.get(self.next) {
            if fault.tick > tick {
                break;
            }
            self.next += 1;
            if fault.tick < tick {
                continue;
            }
            let outcome = self.apply(&fault);
            out.push(Played {
                tick,
                agent: fault.agent,
                cause: Cause::Fault(fault),
                outcome,
            });
        }
        for s in &mut self.slots {
            if let State::Absent { until: Some(u), .. } = s.state
                && u <= tick
            {
                s.state = State::Present;
                out.push(Played {
                    tick,
                    agent: s.agent,
                    cause: Cause::AbsenceOver,
                    outcome: Ok(Change::Back),
                });
            }
        }
        for s in &mut self.slots {
            if let State::Lost { rejoin_at: Some(t) } = s.state
                && t <= tick
            {
                s.state = State::Present;
                s.restarts += 1;
                out.push(Played {
                    tick,
                    agent: s.agent,
                    cause: Cause::Restart,
                    outcome: Ok(Change::Rejoined),
                });
            }
        }
        out
    }

    /// What `fault` does to its agent now.
    fn apply(&mut self, fault: &FaultEvent) -> Result<Change, Skip> {
        let until_continue = self.next_continue(fault.agent, fault.tick);
        let Some(s) = self.slot_mut(fault.agent) else {
            return Err(Skip::Lost);
        };
        let (tick, state) = (fault.tick, s.state);
        match (fault.kind, state) {
            (FaultKind::Kill | FaultKind::Crash, State::Lost { .. }) => Err(Skip::Lost),
            (FaultKind::Kill | FaultKind::Crash, _) => {
                s.state = State::Lost {
                    rejoin_at: s.rule.rejoin_tick(tick, s.restarts),
                };
                // An absent agent (stopped or silent) takes part in no phase of its tick, as
                // its process cannot: killed, it is lost before the first, whatever the phase.
                let cut = if fault.kind == FaultKind::Kill && matches!(state, State::Present) {
                    fault.phase
                } else {
                    Cut::Observe
                };
                Ok(Change::Lost(cut))
            }
            (FaultKind::Stop | FaultKind::Silence, State::Lost { .. }) => Err(Skip::Lost),
            (FaultKind::Stop | FaultKind::Silence, State::Absent { .. }) => Err(Skip::Absent),
            (FaultKind::Stop, State::Present) => {
                s.state = State::Absent {
                    until: until_continue,
                    stopped: true,
                };
                Ok(Change::Absent)
            }
            (FaultKind::Silence, State::Present) => {
                s.state = State::Absent {
                    until: Some(tick.saturating_add(fault.duration.unwrap_or(1).max(1))),
                    stopped: false,
                };
                Ok(Change::Absent)
            }
            (FaultKind::Continue, State::Absent { stopped: true, .. }) => {
                s.state = State::Present;
                Ok(Change::Back)
            }
            (FaultKind::Continue, _) => Err(Skip::NotStopped),
            (FaultKind::Rejoin, State::Lost { .. }) => {
                s.state = State::Present;
                s.restarts += 1;
                Ok(Change::Rejoined)
            }
            (FaultKind::Rejoin, _) => Err(Skip::NotLost),
        }
    }

    /// The tick of `agent`'s first `continue` after `tick`, if the schedule has one.
    fn next_continue(&self, agent: AgentId, tick: u32) -> Option<u32> {
        self.schedule[self.next..]
            .iter()
            .find(|e| e.agent == agent && e.kind == FaultKind::Continue && e.tick > tick)
            .map(|e| e.tick)
    }

    /// The runtime lost `agent` in `tick` without a fault of the plan (an outside kill, a
    /// missed deadline): it is lost from now on, and started again by its rule if `restart`
    /// (the rule's policy wants it for how its process ended).
    pub fn lost(&mut self, agent: AgentId, tick: u32, restart: bool) {
        if let Some(s) = self.slot_mut(agent)
            && !matches!(s.state, State::Lost { .. })
        {
            let rejoin_at = if restart {
                s.rule.rejoin_tick(tick, s.restarts)
            } else {
                None
            };
            s.state = State::Lost { rejoin_at };
        }
    }

    /// Whether `agent` takes part, or will again: it is not lost, or a restart or a `rejoin`
    /// of the schedule is to come.
    pub fn coming_back(&self, agent: AgentId) -> bool {
        let Some(s) = self.slots.iter().find(|s| s.agent == agent) else {
            return false;
        };
        match s.state {
            State::Lost { rejoin_at: None } => self.schedule[self.next..]
                .iter()
                .any(|e| e.agent == agent && e.kind == FaultKind::Rejoin),
            _ => true,
        }
    }

    /// A lost `agent` is back without the plan (it joined again by itself).
    pub fn rejoined(&mut self, agent: AgentId) {
        if let Some(s) = self.slot_mut(agent)
            && matches!(s.state, State::Lost { .. })
        {
            s.state = State::Present;
        }
    }

    /// What `agent`'s process plays itself from tick `from` on, if the plan goes as planned:
    /// the ticks of its crashes, and its absences `[from, until)` (until none: to the end).
    pub fn self_played(&self, agent: AgentId, from: u32) -> SelfPlayed {
        let mut ahead = self.clone();
        let mut out = SelfPlayed::default();
        let mut since: Option<u32> = None;
        let mut tick = from;
        while tick < self.iterations {
            for p in ahead.begin_tick(tick) {
                if p.agent != agent {
                    continue;
                }
                match (p.cause, p.outcome) {
                    (Cause::Fault(f), Ok(Change::Lost(_))) if f.kind == FaultKind::Crash => {
                        out.crashes.push(tick);
                    }
                    _ => {}
                }
                match p.outcome {
                    Ok(Change::Absent) => since = Some(tick),
                    Ok(Change::Back | Change::Lost(_)) => {
                        if let Some(s) = since.take() {
                            out.absences.push((s, Some(tick)));
                        }
                    }
                    _ => {}
                }
            }
            tick = match ahead.next_event_after(tick) {
                Some(t) => t,
                None => break,
            };
        }
        if let Some(s) = since {
            out.absences.push((s, None));
        }
        out
    }

    /// The first tick after `tick` at which something may happen: a fault of the schedule, an
    /// absence running out, a restart.
    fn next_event_after(&self, tick: u32) -> Option<u32> {
        let fault = self.schedule[self.next..]
            .iter()
            .map(|e| e.tick)
            .find(|&t| t > tick);
        let states = self.slots.iter().filter_map(|s| match s.state {
            State::Absent { until, .. } => until,
            State::Lost { rejoin_at } => rejoin_at,
            State::Present => None,
        });
        fault.into_iter().chain(states).filter(|&t| t > tick).min()
    }
}

/// What an agent's process plays itself: see [`FaultPlan::self_played`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SelfPlayed {
    pub crashes: Vec<u32>,
    pub absences: Vec<(u32, Option<u32>)>,
}

#[cfg(test)]
#[path = "fault_plan_tests.rs"]
mod tests;
