//! The world as notary of agreements on an imperfect network (SPEC section 12): an agreement
//! counts only when both parties report it, the hunter in its negotiation report and the
//! gatherer in its step, in the same tick or within `comms.timeout` ticks of each other.
//! Otherwise the world tells both, in their next observation, that there is none; the task
//! stays held by the hunter, and no task is ever assigned to a gatherer that does not know it.

use super::*;
use crate::ground::messages::Claim;

/// One party's word, waiting for the other's.
#[derive(Clone, Debug, PartialEq)]
struct Said<T> {
    word: T,
    tick: u32,
}

/// Agreements reported by one party only, in the order they were reported.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Notary {
    hunters: Vec<Said<Agreement>>,
    gatherers: Vec<Said<(u32, Claim)>>,
}

impl Notary {
    pub(super) fn hunter_says(&mut self, a: Agreement, tick: u32) {
        self.hunters.push(Said { word: a, tick });
    }

    pub(super) fn gatherer_says(&mut self, gatherer: u32, c: Claim, tick: u32) {
        self.gatherers.push(Said {
            word: (gatherer, c),
            tick,
        });
    }

    /// Agreements pending (either party), for the invariant's books.
    pub(super) fn pending(&self) -> usize {
        self.hunters.len() + self.gatherers.len()
    }
}

impl World {
    /// End of a tick: book the agreements both parties reported; void those one party
    /// reported longer than the timeout ago, or whose task is no longer the hunter's.
    pub(super) fn settle_agreements(&mut self) {
        let timeout = self.params.comms.timeout;
        let tick = self.tick;
        let hunters = std::mem::take(&mut self.notary.hunters);
        for h in hunters {
            let a = h.word;
            let matching = self.notary.gatherers.iter().position(|g| {
                let (gatherer, c) = g.word;
                gatherer == a.gatherer
                    && c.hunter == a.hunter
                    && c.task == a.task
                    && c.share_gatherer == a.share_gatherer
            });
            let held = self.held_by(a.task, a.hunter);
            match matching {
                Some(i) if held => {
                    self.notary.gatherers.remove(i);
                    self.book_agreement(a);
                    let agreed = self.tasks[a.task as usize].state
                        == TaskState::Assigned {
                            agent: AgentId::gatherer(a.gatherer),
                        };
                    self.tell(AgentId::hunter(a.hunter), a.task, agreed);
                    self.tell(AgentId::gatherer(a.gatherer), a.task, agreed);
                    if let Some(gi) = self.slot(AgentId::gatherer(a.gatherer))
                        && agreed
                    {
                        // It may stand on the task already.
                        self.try_gather(gi);
                    }
                }
                _ if !held || tick.saturating_sub(h.tick) >= timeout => {
                    self.voided += 1;
                    self.tell(AgentId::hunter(a.hunter), a.task, false);
                }
                _ => self.notary.hunters.push(h),
            }
        }
        let gatherers = std::mem::take(&mut self.notary.gatherers);
        for g in gatherers {
            let (gatherer, c) = g.word;
            if !self.held_by(c.task, c.hunter) || tick.saturating_sub(g.tick) >= timeout {
                self.voided += 1;
                self.tell(AgentId::gatherer(gatherer), c.task, false);
            } else {
                self.notary.gatherers.push(g);
            }
        }
    }

    fn held_by(&self, task: TaskId, hunter: u32) -> bool {
        self.tasks
            .get(task as usize)
            .is_some_and(|t| t.state == TaskState::Held { hunter })
            && self
                .slot(AgentId::hunter(hunter))
                .is_some_and(|i| self.bodies[i].holding == Some(task))
    }

    pub(super) fn tell(&mut self, id: AgentId, task: TaskId, agreed: bool) {
        if let Some(i) = self.slot(id) {
            self.bodies[i].settled.push(Settlement { task, agreed });
        }
    }

    /// Agreements one party reported and the other not yet.
    pub fn agreements_pending(&self) -> usize {
        self.notary.pending()
    }
}
