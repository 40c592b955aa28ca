//! What the world books for the allocators other than the paper's scheme: the claims of a
//! gatherer-side allocator (`TaskRoute::Claims`), checked as any agent's message (the task announced
//! by that hunter this tick and still held, the gatherer's room, the first claim of a task
//! only, a share in [0, 1]), and the report's `allocation` section.

use super::*;
use crate::ground::error::ClaimRefusal;
use crate::ground::messages::Claim;
use crate::mission::metrics::AllocationReport;

impl World {
    /// Phase 5: gatherer `gatherer`'s claim, in its step (sender order: the first claim of a
    /// task is booked). Both parties hear the world's word in their next observation.
    pub(super) fn handle_claim(&mut self, gatherer: u32, c: Claim) -> Result<(), ProtocolError> {
        self.allocation.claims += 1;
        let why = self.claim_refusal(gatherer, &c);
        let Some(why) = why else {
            self.book_agreement(Agreement {
                hunter: c.hunter,
                gatherer,
                task: c.task,
                share_hunter: 1.0 - c.share_gatherer,
                share_gatherer: c.share_gatherer,
                kind: NegotiationKind::Claim,
            });
            self.allocation.booked += 1;
            self.tell(AgentId::hunter(c.hunter), c.task, true);
            self.tell(AgentId::gatherer(gatherer), c.task, true);
            return Ok(());
        };
        let a = &mut self.allocation;
        match why {
            ClaimRefusal::NotAnnounced => a.refused_not_announced += 1,
            ClaimRefusal::NoRoom => a.refused_no_room += 1,
            ClaimRefusal::Taken => a.refused_taken += 1,
            ClaimRefusal::BadShare => a.refused_bad_share += 1,
        }
        self.tell(AgentId::gatherer(gatherer), c.task, false);
        Err(ProtocolError::ClaimRefused {
            gatherer,
            task: c.task,
            why,
        })
    }

    fn claim_refusal(&self, gatherer: u32, c: &Claim) -> Option<ClaimRefusal> {
        if !(c.share_gatherer.is_finite() && (0.0..=1.0).contains(&c.share_gatherer)) {
            return Some(ClaimRefusal::BadShare);
        }
        let announced = self
            .board
            .iter()
            .any(|a| a.task == c.task && a.hunter == c.hunter);
        let state = self.tasks.get(c.task as usize).map(|t| t.state);
        if announced && matches!(state, Some(TaskState::Assigned { .. })) {
            return Some(ClaimRefusal::Taken);
        }
        let held = self
            .slot(AgentId::hunter(c.hunter))
            .is_some_and(|i| self.bodies[i].holding == Some(c.task))
            && state == Some(TaskState::Held { hunter: c.hunter });
        if !announced || !held {
            return Some(ClaimRefusal::NotAnnounced);
        }
        let me = AgentId::gatherer(gatherer);
        let assigned = self
            .tasks
            .iter()
            .filter(|t| t.state == TaskState::Assigned { agent: me })
            .count();
        if assigned >= self.params.gatherer_queue as usize {
            return Some(ClaimRefusal::NoRoom);
        }
        None
    }

    /// The report's `allocation` section (none for the paper's scheme).
    pub(super) fn allocation_report(&self) -> Option<AllocationReport> {
        let p = &self.params;
        (p.scheme == Scheme::HunterGatherer && !p.allocator.is_scheme()).then(|| AllocationReport {
            allocator: p.allocator.name().to_owned(),
            booked: match p.route() {
                TaskRoute::Claims => self.allocation.booked,
                TaskRoute::Planner => self.allocation.booked,
                _ => self.mission.agreements,
            },
            ..self.allocation.clone()
        })
    }
}
