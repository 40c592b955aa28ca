//! The fault plan on the world's side (docs/model.md, "Faults"): what the launcher said its plan
//! did at the start of a tick becomes the roster's (lost, absent, back) and the model's events,
//! whatever the processes managed to do; a planned loss within a tick is made by the world
//! itself, ending the process before that phase; and an unplanned loss is given the phase from
//! which the agent's messages went unused (and, for a gatherer lost mid-negotiation, how many of
//! each hunter's requests it answered), so that a re-simulation can play it again.

use super::IpcWorld;
use crate::supervise::{self, Begun, WorldLine};
use hgmp_engine::transport::TransportError;
use hgmp_model::fault_plan::{Change, Played, Skip};
use hgmp_model::faults::Cut;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::world::{Noticed, TickEvent};
use hgmp_proto::agent_to_world::ToWorld;
use tracing::{info, warn};

/// How the roster's `how` of a loss says the world noticed it.
pub(super) fn noticed(how: &str) -> Noticed {
    match how {
        supervise::DEAD_NODE => Noticed::DeadNode,
        supervise::EXITED => Noticed::Exited,
        supervise::DEADLINE => Noticed::Deadline,
        super::PLANNED => Noticed::Plan,
        _ => Noticed::Runtime,
    }
}

/// The number of the phase a protocol phase's name is (`phase::name`), 0 if none.
fn phase_number(name: &str) -> u8 {
    match name {
        "observe" => 1,
        "announce" => 2,
        "ready" => 3,
        "negotiate" => 4,
        "move" => 5,
        _ => 0,
    }
}

impl IpcWorld {
    /// The start of tick `tick` as the launcher began it: the plan's changes made in the
    /// roster, the restarted agents waited for (their JOIN, up to the join deadline), and what
    /// happened before the tick without the plan (losses found, agents back by themselves).
    pub(super) fn start_events(
        &mut self,
        tick: u32,
        begun: Begun,
    ) -> Result<Vec<TickEvent>, TransportError> {
        self.plan_cuts.clear();
        self.silent_now.clear();
        self.missing_from = vec![None; self.roster.len()];
        let Begun {
            mut played,
            mut restarted,
        } = begun;
        for p in &played {
            self.prepare(tick, p);
            if p.change() == Some(Change::Rejoined) && !restarted.contains(&p.agent) {
                restarted.push(p.agent);
            }
        }
        let back = self.take_in(tick, &restarted)?;
        for p in &mut played {
            if p.change() == Some(Change::Rejoined) && !back.contains(&p.agent) {
                warn!(agent = %p.agent, tick, "the plan's replacement did not join in time");
                p.outcome = Err(Skip::Late);
                self.late.push((p.agent, tick));
            }
        }
        let planned: Vec<AgentId> = played
            .iter()
            .filter(|p| p.change() == Some(Change::Rejoined))
            .map(|p| p.agent)
            .collect();
        let mut events: Vec<TickEvent> = played.into_iter().map(TickEvent::Played).collect();
        events.extend(self.unplanned_losses(false));
        for agent in back.into_iter().filter(|a| !planned.contains(a)) {
            events.push(TickEvent::Rejoined {
                agent,
                restarted: restarted.contains(&agent),
            });
        }
        Ok(events)
    }

    /// Make the roster's part of what the plan did.
    fn prepare(&mut self, tick: u32, p: &Played) {
        let Some(slot) = self.roster.slot_of(p.agent) else {
            return;
        };
        match p.change() {
            Some(Change::Lost(Cut::Observe)) => {
                self.roster.lose_planned(slot, tick);
            }
            Some(Change::Lost(cut)) => self.plan_cuts.push((slot, cut)),
            Some(Change::Absent) => self.roster.set_absent(slot, true),
            Some(Change::Back) => self.roster.set_absent(slot, false),
            Some(Change::Rejoined) | None => {}
        }
    }

    /// The planned losses of this tick that come before `cut`: the world ends their processes
    /// (a SIGKILL to the pid they joined with) and gives up on them, whatever they send.
    pub(super) fn kill_planned(&mut self, cut: Cut) {
        let tick = self.tick;
        let due: Vec<usize> = self
            .plan_cuts
            .iter()
            .filter(|(_, c)| *c == cut)
            .map(|(slot, _)| *slot)
            .collect();
        for slot in due {
            let agent = self.roster.agent(slot);
            if let Some(p) = self.roster.proc_of(slot)
                && p.alive()
            {
                info!(%agent, tick, phase = cut.name(), "fault: kill (by the world)");
                let pid = nix::unistd::Pid::from_raw(p.pid as i32);
                if let Err(e) = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGKILL) {
                    warn!(%agent, "the planned kill failed: {e}");
                }
            }
            self.roster.lose_planned(slot, tick);
        }
    }

    /// Whether the plan ends `slot` during this tick before phase `phase` (its messages from
    /// that phase on are not used).
    pub(super) fn planned_cut_before(&self, slot: usize, phase: u8) -> bool {
        self.plan_cuts
            .iter()
            .any(|(s, c)| *s == slot && !c.takes_part_in(phase))
    }

    /// Steps of slots the plan ends before their move: not used.
    pub(super) fn drop_cut_steps(&self, got: &mut [Option<ToWorld>]) {
        for (slot, g) in got.iter_mut().enumerate() {
            if self.planned_cut_before(slot, 5) {
                *g = None;
            }
        }
    }

    /// A barrier of phase `phase` (1 to 5) ended without `slot`'s message.
    pub(super) fn note_missing(&mut self, slot: usize, phase: u8) {
        if let Some(m) = self.missing_from.get_mut(slot) {
            *m = Some(m.map_or(phase, |p| p.min(phase)));
        }
    }

    /// The losses the roster found that the model has not heard of, as events (the launcher
    /// told of each): before the tick, or `during` it, where each stopped taking part (with
    /// what a gatherer lost mid-negotiation answered first).
    fn unplanned_losses(&mut self, during: bool) -> Vec<TickEvent> {
        let mut out = Vec::new();
        for agent in self.roster.take_lost() {
            let Some(loss) = self.roster.last_loss_of(agent).cloned() else {
                continue;
            };
            if let Some(s) = &self.supervisor {
                s.say(&WorldLine::Lost {
                    agent,
                    tick: loss.tick,
                    how: loss.how.to_owned(),
                });
            }
            let slot = self.roster.slot_of(agent).unwrap_or(0);
            let cut = if during {
                self.cut_of(slot)
            } else {
                Cut::Observe
            };
            if agent.role == Role::Gatherer && cut > Cut::Negotiate {
                out.extend(self.answered(agent));
            }
            out.push(TickEvent::Lost {
                agent,
                cut,
                noticed: noticed(loss.how),
            });
        }
        out
    }

    /// What the hunters said `gatherer` answered of their requests before it fell silent to
    /// them this tick, as events (a hunter that names it twice: the first time counts; the
    /// others had all their requests answered).
    fn answered(&self, gatherer: AgentId) -> Vec<TickEvent> {
        let mut out: Vec<TickEvent> = Vec::new();
        for &(g, h, requests) in &self.silent_now {
            let hunter = AgentId::hunter(h);
            let named = out
                .iter()
                .any(|e| matches!(e, TickEvent::Answered { hunter: n, .. } if *n == hunter));
            if g == gatherer.index && !named {
                out.push(TickEvent::Answered {
                    gatherer,
                    hunter,
                    requests,
                });
            }
        }
        out
    }

    /// Phase 4's messages (`got`, by slot): the gatherers each hunter said fell silent to it.
    pub(super) fn note_silent(&mut self, got: &[Option<ToWorld>]) {
        for (slot, m) in got.iter().enumerate() {
            let (Some(m), hunter) = (m, self.roster.agent(slot)) else {
                continue;
            };
            if hunter.role != Role::Hunter {
                continue;
            }
            for (g, answered) in m.silent() {
                self.silent_now.push((g, hunter.index, answered));
            }
        }
    }

    /// The end of the tick: the planned losses after every phase, the deadlines missed in it,
    /// and the unplanned losses with the phase from which their messages were not used.
    pub(super) fn end_events(&mut self) -> Vec<TickEvent> {
        self.kill_planned(Cut::End);
        let tick = self.tick;
        let mut out: Vec<TickEvent> = self
            .roster
            .misses
            .iter()
            .filter(|m| m.tick == tick)
            .map(|m| TickEvent::Missed {
                agent: m.agent,
                phase: phase_number(m.phase),
            })
            .collect();
        out.extend(self.unplanned_losses(true));
        out
    }

    /// Where in this tick `slot`, lost during it, stopped taking part: before the first phase
    /// whose message the world waited for in vain, or did not use (a step not taken). A
    /// gatherer that went mid-negotiation took no step, and answered what the hunters said
    /// (`answered`).
    fn cut_of(&self, slot: usize) -> Cut {
        let first = self.missing_from.get(slot).copied().flatten();
        first.and_then(Cut::from_phase).unwrap_or(Cut::End)
    }
}
