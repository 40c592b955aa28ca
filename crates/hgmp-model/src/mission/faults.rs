//! Fault schedules (SPEC section 8): what is done to which agent at which tick. A schedule is a
//! pure function of the specs, the team and the mission's seed (its own random stream), so the
//! same config gives the same faults; `fault_plan.rs` plays it as events of the model.

use crate::ground::ids::{AgentId, Role};
use crate::ground::rng::{self, Stream};
use rand::RngExt;
use serde::Serialize;

/// What is done to an agent (the order is the order of one agent's faults within a tick).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// SIGKILL: the agent is lost.
    Kill,
    /// SIGSTOP: the agent is absent until its `continue` (`duration` ticks later, if given).
    Stop,
    /// SIGCONT: a stopped agent is back.
    Continue,
    /// The agent aborts itself: it is lost.
    Crash,
    /// The agent answers nothing for `duration` ticks: it is absent.
    Silence,
    /// A fresh process of a lost agent joins (as a restart would).
    Rejoin,
}

impl FaultKind {
    pub const ALL: [FaultKind; 6] = [
        FaultKind::Kill,
        FaultKind::Stop,
        FaultKind::Continue,
        FaultKind::Crash,
        FaultKind::Silence,
        FaultKind::Rejoin,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Kill => "kill",
            FaultKind::Stop => "stop",
            FaultKind::Continue => "continue",
            FaultKind::Crash => "crash",
            FaultKind::Silence => "silence",
            FaultKind::Rejoin => "rejoin",
        }
    }

    pub fn from_name(name: &str) -> Option<FaultKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Where in its tick an agent stops taking part when it is lost: before the tick (the world
/// hears of the loss at its start), before one of its phases (its messages from that phase on
/// are not used, and the world hears of the loss at the tick's end), or after them all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cut {
    /// Before phase 1: it takes no part in the tick.
    #[default]
    Observe,
    /// After its observation, before its phase-2 message (share, announcement, drop).
    Announce,
    /// Before phase 3: no readiness.
    Ready,
    /// Before phase 4: it neither negotiates nor answers requests.
    Negotiate,
    /// Before its step.
    Move,
    /// After every message of the tick.
    End,
}

impl Cut {
    pub const ALL: [Cut; 6] = [
        Cut::Observe,
        Cut::Announce,
        Cut::Ready,
        Cut::Negotiate,
        Cut::Move,
        Cut::End,
    ];

    /// The name of the phase it comes before (`end`: after the tick's last).
    pub fn name(self) -> &'static str {
        match self {
            Cut::Observe => "observe",
            Cut::Announce => "announce",
            Cut::Ready => "ready",
            Cut::Negotiate => "negotiate",
            Cut::Move => "move",
            Cut::End => "end",
        }
    }

    pub fn from_name(name: &str) -> Option<Cut> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The number of the phase it comes before (SPEC section 7: 1 to 5; 6 after them).
    pub fn phase(self) -> u8 {
        match self {
            Cut::Observe => 1,
            Cut::Announce => 2,
            Cut::Ready => 3,
            Cut::Negotiate => 4,
            Cut::Move => 5,
            Cut::End => 6,
        }
    }

    /// The cut before phase `phase` (1 to 6).
    pub fn from_phase(phase: u8) -> Option<Cut> {
        Self::ALL.into_iter().find(|c| c.phase() == phase)
    }

    /// Whether an agent cut here still takes part in phase `phase` (1 to 5) of its tick.
    pub fn takes_part_in(self, phase: u8) -> bool {
        phase < self.phase()
    }
}

/// Whom a fault hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Target {
    Agent(AgentId),
    /// A random agent of this role, drawn at each event.
    Role(Role),
    /// A random agent of the team, drawn at each event.
    Random,
}

/// When a fault happens.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum When {
    At(u32),
    /// Every `every` ticks from `from` to `until` (included).
    Every {
        every: u32,
        from: u32,
        until: u32,
    },
    /// At each tick of [from, until] with probability `rate`.
    Rate {
        rate: f64,
        from: u32,
        until: u32,
    },
}

/// One entry of `[[faults]]` or `--fault`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FaultSpec {
    pub kind: FaultKind,
    pub target: Target,
    pub when: When,
    /// `stop`: ticks until the SIGCONT; `silence`: ticks without an answer.
    pub duration: Option<u32>,
    /// `kill`: where in its tick the agent is lost (before the tick by default).
    pub phase: Cut,
}

/// One fault of a schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct FaultEvent {
    pub tick: u32,
    pub agent: AgentId,
    pub kind: FaultKind,
    pub duration: Option<u32>,
    pub phase: Cut,
}

/// Every fault of `specs` in a mission of `team` over `iterations` ticks with `seed`, by tick
/// (then agent, kind). A `stop` with a duration brings its `continue`; a tick beyond the
/// mission, or a target the team does not have, gives nothing.
pub fn schedule(
    specs: &[FaultSpec],
    team: &[AgentId],
    iterations: u32,
    seed: u64,
) -> Vec<FaultEvent> {
    let mut out = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let mut rng = rng::stream(seed, Stream::Faults(i as u32));
        let ticks: Vec<u32> = match spec.when {
            When::At(t) => vec![t],
            When::Every { every, from, until } => (from..=until.min(iterations))
                .step_by(every.max(1) as usize)
                .collect(),
            When::Rate { rate, from, until } => (from..=until.min(iterations))
                .filter(|_| rng.random_bool(rate.clamp(0.0, 1.0)))
                .collect(),
        };
        let pool: Vec<AgentId> = match spec.target {
            Target::Agent(a) => team.iter().copied().filter(|t| *t == a).collect(),
            Target::Role(r) => team.iter().copied().filter(|t| t.role == r).collect(),
            Target::Random => team.to_vec(),
        };
        if pool.is_empty() {
            continue;
        }
        for t in ticks.into_iter().filter(|&t| t < iterations) {
            let agent = pool[rng.random_range(0..pool.len())];
            out.push(FaultEvent {
                tick: t,
                agent,
                kind: spec.kind,
                duration: spec.duration,
                phase: spec.phase,
            });
            if let (FaultKind::Stop, Some(d)) = (spec.kind, spec.duration)
                && t.saturating_add(d) < iterations
            {
                out.push(FaultEvent {
                    tick: t + d,
                    agent,
                    kind: FaultKind::Continue,
                    duration: None,
                    phase: Cut::Observe,
                });
            }
        }
    }
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn team() -> Vec<AgentId> {
        (0..4)
            .map(AgentId::hunter)
            .chain((0..2).map(AgentId::gatherer))
            .collect()
    }

    #[test]
    fn the_same_seed_gives_the_same_schedule() {
        let specs = [
            FaultSpec {
                kind: FaultKind::Kill,
                target: Target::Random,
                when: When::Every {
                    every: 50,
                    from: 50,
                    until: 1000,
                },
                duration: None,
                phase: Cut::Observe,
            },
            FaultSpec {
                kind: FaultKind::Crash,
                target: Target::Role(Role::Hunter),
                when: When::Rate {
                    rate: 0.01,
                    from: 0,
                    until: 1000,
                },
                duration: None,
                phase: Cut::Observe,
            },
        ];
        let a = schedule(&specs, &team(), 1000, 7);
        assert_eq!(a, schedule(&specs, &team(), 1000, 7));
        assert_ne!(a, schedule(&specs, &team(), 1000, 8));
        let kills: Vec<&FaultEvent> = a.iter().filter(|e| e.kind == FaultKind::Kill).collect();
        assert_eq!(kills.len(), 19, "ticks 50, 100, ..., 950");
        assert!(kills.iter().all(|e| e.tick % 50 == 0));
        // A random agent: more than one is hit.
        let mut hit: Vec<AgentId> = kills.iter().map(|e| e.agent).collect();
        hit.sort();
        hit.dedup();
        assert!(hit.len() > 1);
        let crashes = a.iter().filter(|e| e.kind == FaultKind::Crash).count();
        assert!((1..40).contains(&crashes), "{crashes} crashes at rate 0.01");
        assert!(
            a.iter()
                .filter(|e| e.kind == FaultKind::Crash)
                .all(|e| e.agent.role == Role::Hunter)
        );
        assert!(a.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn a_stop_with_a_duration_brings_its_continue() {
        let g = AgentId::gatherer(1);
        let specs = [FaultSpec {
            kind: FaultKind::Stop,
            target: Target::Agent(g),
            when: When::At(100),
            duration: Some(100),
            phase: Cut::Observe,
        }];
        let s = schedule(&specs, &team(), 1000, 0);
        assert_eq!(
            s,
            vec![
                FaultEvent {
                    tick: 100,
                    agent: g,
                    kind: FaultKind::Stop,
                    duration: Some(100),
                    phase: Cut::Observe,
                },
                FaultEvent {
                    tick: 200,
                    agent: g,
                    kind: FaultKind::Continue,
                    duration: None,
                    phase: Cut::Observe,
                },
            ]
        );
        // An agent the team does not have, or a tick past the end: nothing.
        let none = FaultSpec {
            target: Target::Agent(AgentId::gatherer(9)),
            ..specs[0]
        };
        assert!(schedule(&[none], &team(), 1000, 0).is_empty());
        let late = FaultSpec {
            when: When::At(1000),
            ..specs[0]
        };
        assert!(schedule(&[late], &team(), 1000, 0).is_empty());
    }
}
