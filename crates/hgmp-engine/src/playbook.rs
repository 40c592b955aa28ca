//! What the in-process transport plays on its agents at tick boundaries: a fault plan (the
//! schedule and the restart rules, `hgmp run --transport inproc`), or a script of what happened
//! in a recorded mission, tick by tick (`hgmp replay --verify` of a faulted mission, planned or
//! not). Either way the same `TickEvent`s the world plays.

use hgmp_model::fault_plan::{Change, FaultPlan};
use hgmp_model::faults::Cut;
use hgmp_model::messages::AgentId;
use hgmp_model::world::TickEvent;

/// The faults an in-process mission plays.
#[derive(Clone, Debug)]
pub enum Playbook {
    Plan(FaultPlan),
    Script(Script),
}

impl Playbook {
    /// What happens at the start of `tick` (ticks in order, each once).
    pub fn begin_tick(&mut self, tick: u32) -> Vec<TickEvent> {
        match self {
            Playbook::Plan(p) => p
                .begin_tick(tick)
                .into_iter()
                .map(TickEvent::Played)
                .collect(),
            Playbook::Script(s) => s.at(tick).0.to_vec(),
        }
    }

    /// What happens during `tick` that the runtime found (unplanned losses, missed
    /// deadlines): only a script has any.
    pub fn during(&self, tick: u32) -> &[TickEvent] {
        match self {
            Playbook::Plan(_) => &[],
            Playbook::Script(s) => s.at(tick).1,
        }
    }
}

/// A recorded mission's events, tick by tick: those of the start of each tick and those during
/// it, each in the order they happened.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Script {
    ticks: Vec<(Vec<TickEvent>, Vec<TickEvent>)>,
}

impl Script {
    /// The script of every tick's events (tick 0 first), as the world logged them.
    pub fn new(per_tick: Vec<Vec<TickEvent>>) -> Self {
        let ticks = per_tick
            .into_iter()
            .map(|events| events.into_iter().partition(|e| !during_the_tick(e)))
            .collect();
        Script { ticks }
    }

    /// Whether nothing happens in any tick.
    pub fn is_empty(&self) -> bool {
        self.ticks.iter().all(|(a, b)| a.is_empty() && b.is_empty())
    }

    fn at(&self, tick: u32) -> (&[TickEvent], &[TickEvent]) {
        match self.ticks.get(tick as usize) {
            Some((a, b)) => (a, b),
            None => (&[], &[]),
        }
    }
}

/// Whether an event of a tick's log happened after its start.
fn during_the_tick(e: &TickEvent) -> bool {
    match e {
        TickEvent::Played(_) | TickEvent::Rejoined { .. } => false,
        TickEvent::Lost { cut, .. } => *cut != Cut::Observe,
        TickEvent::Missed { .. } | TickEvent::Answered { .. } => true,
    }
}

/// Where an agent of the in-process transport stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Presence {
    /// It takes part; with a cut, only in the phases before it (it is lost at the tick's end).
    Here(Option<Cut>),
    /// It takes no part and keeps its state.
    Absent,
    /// Lost: its state is gone.
    Gone,
}

impl Presence {
    /// Whether it takes part in phase `phase` (1 to 5) of this tick.
    pub fn takes_part_in(self, phase: u8) -> bool {
        match self {
            Presence::Here(None) => true,
            Presence::Here(Some(cut)) => cut.takes_part_in(phase),
            Presence::Absent | Presence::Gone => false,
        }
    }

    /// What `e` makes of the presence of agent `agent` (`Fresh` when its state must be
    /// replaced by a fresh one).
    pub fn after(self, agent: AgentId, e: &TickEvent) -> Option<(Presence, bool)> {
        let (who, change) = match *e {
            TickEvent::Played(p) => (p.agent, p.change()?),
            TickEvent::Lost { agent, cut, .. } => (agent, Change::Lost(cut)),
            TickEvent::Rejoined { agent, .. } => (agent, Change::Rejoined),
            TickEvent::Missed { .. } | TickEvent::Answered { .. } => return None,
        };
        if who != agent {
            return None;
        }
        Some(match change {
            Change::Lost(Cut::Observe) => (Presence::Gone, true),
            Change::Lost(cut) => (Presence::Here(Some(cut)), false),
            Change::Absent => (Presence::Absent, false),
            Change::Back => (Presence::Here(None), false),
            Change::Rejoined => (Presence::Here(None), true),
        })
    }
}
