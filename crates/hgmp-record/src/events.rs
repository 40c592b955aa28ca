//! A tick's events (`hgmp_model::world::TickEvent`: faults played, losses, rejoins, missed
//! deadlines) to and from the recording's [`EventRec`], and a recording's events as the script
//! a re-simulation plays (`hgmp_engine::playbook::Script`). Reading checks every number (slot,
//! kind, phase, reason), so a corrupt record is an error, never a wrong event.

use crate::format::{CauseRec, EventRec, Frame, OutcomeRec};
use hgmp_engine::playbook::Script;
use hgmp_model::fault_plan::{Cause, Change, Played, Skip};
use hgmp_model::faults::{Cut, FaultEvent, FaultKind};
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::world::{Noticed, TickEvent};

fn index<T: PartialEq>(all: &[T], v: &T) -> u8 {
    all.iter().position(|x| x == v).unwrap_or(0) as u8
}

fn nth<T: Copy>(all: &[T], i: u8, what: &str) -> Result<T, String> {
    all.get(usize::from(i))
        .copied()
        .ok_or_else(|| format!("{what} {i}, allowed 0..={}", all.len() - 1))
}

fn cut(phase: u8) -> Result<Cut, String> {
    Cut::from_phase(phase).ok_or_else(|| format!("phase {phase}, allowed 1..=6"))
}

/// The record of `e`, its agents as slots (`slot` of an agent; agents of the header).
pub fn record(e: &TickEvent, slot: impl Fn(AgentId) -> u32) -> EventRec {
    match *e {
        TickEvent::Played(p) => EventRec::Played {
            slot: slot(p.agent),
            cause: match p.cause {
                Cause::Fault(f) => CauseRec::Fault {
                    kind: index(&FaultKind::ALL, &f.kind),
                    duration: f.duration,
                    phase: f.phase.phase(),
                },
                Cause::Restart => CauseRec::Restart,
                Cause::AbsenceOver => CauseRec::AbsenceOver,
            },
            outcome: match p.outcome {
                Ok(Change::Lost(c)) => OutcomeRec::Lost(c.phase()),
                Ok(Change::Absent) => OutcomeRec::Absent,
                Ok(Change::Back) => OutcomeRec::Back,
                Ok(Change::Rejoined) => OutcomeRec::Rejoined,
                Err(s) => OutcomeRec::Skipped(index(&Skip::ALL, &s)),
            },
        },
        TickEvent::Lost {
            agent,
            cut,
            noticed,
        } => EventRec::Lost {
            slot: slot(agent),
            phase: cut.phase(),
            noticed: index(&Noticed::ALL, &noticed),
        },
        TickEvent::Rejoined { agent, restarted } => EventRec::Rejoined {
            slot: slot(agent),
            restarted,
        },
        TickEvent::Missed { agent, phase } => EventRec::Missed {
            slot: slot(agent),
            phase,
        },
        TickEvent::Answered {
            gatherer,
            hunter,
            requests,
        } => EventRec::Answered {
            slot: slot(gatherer),
            hunter: slot(hunter),
            requests,
        },
    }
}

/// The event of record `r` of tick `tick` (`agent` of a slot: none if the header has none),
/// or what is wrong with it.
pub fn event(
    r: &EventRec,
    tick: u32,
    agent: impl Fn(u32) -> Option<AgentId>,
) -> Result<TickEvent, String> {
    let who =
        |slot: u32| agent(slot).ok_or_else(|| format!("agent slot {slot}, which does not exist"));
    Ok(match *r {
        EventRec::Played {
            slot,
            cause,
            outcome,
        } => {
            let agent = who(slot)?;
            let cause = match cause {
                CauseRec::Fault {
                    kind,
                    duration,
                    phase,
                } => Cause::Fault(FaultEvent {
                    tick,
                    agent,
                    kind: nth(&FaultKind::ALL, kind, "fault kind")?,
                    duration,
                    phase: cut(phase)?,
                }),
                CauseRec::Restart => Cause::Restart,
                CauseRec::AbsenceOver => Cause::AbsenceOver,
            };
            let outcome = match outcome {
                OutcomeRec::Lost(p) => Ok(Change::Lost(cut(p)?)),
                OutcomeRec::Absent => Ok(Change::Absent),
                OutcomeRec::Back => Ok(Change::Back),
                OutcomeRec::Rejoined => Ok(Change::Rejoined),
                OutcomeRec::Skipped(s) => Err(nth(&Skip::ALL, s, "reason")?),
            };
            TickEvent::Played(Played {
                tick,
                agent,
                cause,
                outcome,
            })
        }
        EventRec::Lost {
            slot,
            phase,
            noticed,
        } => TickEvent::Lost {
            agent: who(slot)?,
            cut: cut(phase)?,
            noticed: nth(&Noticed::ALL, noticed, "how it was noticed")?,
        },
        EventRec::Rejoined { slot, restarted } => TickEvent::Rejoined {
            agent: who(slot)?,
            restarted,
        },
        EventRec::Missed { slot, phase } => {
            if !(1..=5).contains(&phase) {
                return Err(format!("a missed phase {phase}, allowed 1..=5"));
            }
            TickEvent::Missed {
                agent: who(slot)?,
                phase,
            }
        }
        EventRec::Answered {
            slot,
            hunter,
            requests,
        } => {
            let (gatherer, hunter) = (who(slot)?, who(hunter)?);
            if gatherer.role != Role::Gatherer || hunter.role != Role::Hunter {
                return Err(format!(
                    "requests answered by {gatherer} to {hunter}, allowed a gatherer's to a hunter"
                ));
            }
            TickEvent::Answered {
                gatherer,
                hunter,
                requests,
            }
        }
    })
}

/// Every frame's events as the world logged them, for a re-simulation; `agents`: the header's,
/// in slot order. The frames were read (every event checked), so none is refused here.
pub fn script(frames: &[Frame], agents: &[AgentId]) -> Script {
    let agent = |slot: u32| agents.get(slot as usize).copied();
    let per_tick = frames
        .iter()
        .map(|f| {
            f.events
                .iter()
                .filter_map(|r| event(r, f.tick, agent).ok())
                .collect()
        })
        .collect();
    Script::new(per_tick)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_event_reads_back_and_bad_numbers_are_refused() {
        let agents = [AgentId::hunter(0), AgentId::gatherer(0)];
        let h = agents[0];
        let slot = |a: AgentId| agents.iter().position(|x| *x == a).unwrap() as u32;
        let agent = |s: u32| agents.get(s as usize).copied();
        let g = agents[1];
        let kill = FaultEvent {
            tick: 4,
            agent: g,
            kind: FaultKind::Kill,
            duration: None,
            phase: Cut::Move,
        };
        let events = [
            TickEvent::Played(Played {
                tick: 4,
                agent: g,
                cause: Cause::Fault(kill),
                outcome: Ok(Change::Lost(Cut::Move)),
            }),
            TickEvent::Played(Played {
                tick: 4,
                agent: agents[0],
                cause: Cause::Restart,
                outcome: Err(Skip::Late),
            }),
            TickEvent::Lost {
                agent: agents[0],
                cut: Cut::Ready,
                noticed: Noticed::Deadline,
            },
            TickEvent::Rejoined {
                agent: g,
                restarted: false,
            },
            TickEvent::Missed { agent: g, phase: 3 },
            TickEvent::Answered {
                gatherer: g,
                hunter: h,
                requests: 2,
            },
        ];
        for e in events {
            assert_eq!(event(&record(&e, slot), 4, agent), Ok(e));
        }
        for bad in [
            EventRec::Missed { slot: 0, phase: 6 },
            EventRec::Missed { slot: 7, phase: 2 },
            EventRec::Answered {
                slot: 0,
                hunter: 1,
                requests: 1,
            },
            EventRec::Answered {
                slot: 1,
                hunter: 9,
                requests: 1,
            },
            EventRec::Lost {
                slot: 0,
                phase: 9,
                noticed: 0,
            },
            EventRec::Lost {
                slot: 0,
                phase: 2,
                noticed: 5,
            },
            EventRec::Played {
                slot: 0,
                cause: CauseRec::Fault {
                    kind: 6,
                    duration: None,
                    phase: 1,
                },
                outcome: OutcomeRec::Absent,
            },
            EventRec::Played {
                slot: 0,
                cause: CauseRec::Restart,
                outcome: OutcomeRec::Skipped(5),
            },
        ] {
            assert!(event(&bad, 4, agent).is_err(), "{bad:?}");
        }
    }
}
