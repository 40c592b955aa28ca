//! Agents -> world: join, phase results (announcements, drops, negotiation reports, steps) and
//! "done" barriers. Fan in: every agent publishes, the world subscribes. One flat message type,
//! the header's kind saying which fields mean something.

use crate::header::Header;
use crate::{MAX_GATHERERS, MAX_SILENT, MAX_STEPS};
use iceoryx2::prelude::*;

/// Header kinds of this module.
pub mod kind {
    /// An agent process is up: `pid`, `role`, `index`.
    pub const JOIN: u16 = 10;
    /// Done with the phase in `phase`, nothing to report.
    pub const DONE: u16 = 11;
    /// Phase 2: `share_*`, and an announcement and/or a drop when flagged. With fused phases
    /// also the reply to OBSERVE.
    pub const ANNOUNCE: u16 = 12;
    /// Phase 4: a hunter's negotiation report.
    pub const REPORT: u16 = 13;
    /// Phase 5: the step (`steps_len` tiles). With fused phases also the reply to READY: the
    /// step the agent will take if nobody negotiates this tick, and `readiness_sent` (a
    /// gatherer sent readiness, or, on an imperfect network, a hunter has a conversation due).
    pub const STEP: u16 = 14;
}

/// Role numbers on the wire.
pub mod role {
    pub const HUNTER: u32 = 1;
    pub const GATHERER: u32 = 2;
    pub const GENERALIST: u32 = 3;
}

/// Everything an agent tells the world.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::ToWorld")]
pub struct ToWorld {
    pub header: Header,
    /// JOIN: the process id. DONE: the phase.
    pub pid_or_phase: u32,
    pub role: u32,
    pub index: u32,
    // ANNOUNCE
    pub share_tile: u32,
    pub share_target: u32,
    pub has_announcement: u32,
    pub ann_task: u32,
    pub ann_tile: u32,
    pub ann_first_posted: u32,
    pub has_drop: u32,
    pub drop_task: u32,
    pub drop_reason: u32,
    pub ann_cost: f64,
    // REPORT
    pub rep_task: u32,
    pub rep_kind: u32,
    pub rep_offers_sent: u32,
    pub rep_offers_rejected: u32,
    pub has_agreement: u32,
    pub agr_gatherer: u32,
    pub agr_kind: u32,
    /// STEP sent in reply to READY (fused phases): 1 if this gatherer sent a readiness message.
    pub readiness_sent: u32,
    /// STEP sent in reply to READY (fused phases): the hunter this gatherer sent its readiness
    /// to (`NONE`: none), so that the world wakes only the agents a negotiation involves.
    pub ready_for: u32,
    pub agr_share_hunter: f64,
    pub agr_share_gatherer: f64,
    /// Bit g set: gatherer g took part.
    pub participants: [u64; MAX_GATHERERS / 64],
    // STEP
    pub steps_len: u32,
    pub steps: [u32; MAX_STEPS],
    /// STEP: how many messages this agent process has refused so far (the world adds them to
    /// the report's `invalid_messages`).
    pub refused: u32,
    /// STEP: how many requests this (hunter) process sent to gatherers that got no answer
    /// before the deadline, so far (the world names them in the report's `degraded`).
    pub unanswered: u32,
    /// STEP (imperfect networks): the agreement a gatherer made this tick, for the world as
    /// notary (SPEC section 12).
    pub has_claim: u32,
    pub claim_hunter: u32,
    pub claim_task: u32,
    /// STEP: this tick's counts of negotiation messages (`hgmp_model::comms::Tally::to_words`).
    pub comms: [u32; hgmp_model::comms::TALLY_WORDS],
    pub claim_share: f64,
    /// REPORT or DONE of phase 4 (a hunter): how many gatherers fell silent to it this tick
    /// (a request went unanswered, after which it asked them nothing more); the first
    /// `silent_len` entries of the next two fields say which and after how many answers.
    pub silent_len: u32,
    pub silent_gatherer: [u32; MAX_SILENT],
    /// How many of its requests of this tick each gatherer answered before it fell silent.
    pub silent_answered: [u32; MAX_SILENT],
}

impl ToWorld {
    /// An empty message with this header; fill in the fields of its kind.
    pub fn new(header: Header) -> Self {
        ToWorld {
            header,
            pid_or_phase: 0,
            role: 0,
            index: 0,
            share_tile: 0,
            share_target: crate::NONE,
            has_announcement: 0,
            ann_task: 0,
            ann_tile: 0,
            ann_first_posted: 0,
            has_drop: 0,
            drop_task: 0,
            drop_reason: 0,
            ann_cost: 0.0,
            rep_task: 0,
            rep_kind: 0,
            rep_offers_sent: 0,
            rep_offers_rejected: 0,
            has_agreement: 0,
            agr_gatherer: 0,
            agr_kind: 0,
            readiness_sent: 0,
            ready_for: crate::NONE,
            agr_share_hunter: 0.0,
            agr_share_gatherer: 0.0,
            participants: [0; MAX_GATHERERS / 64],
            steps_len: 0,
            steps: [0; MAX_STEPS],
            refused: 0,
            unanswered: 0,
            has_claim: 0,
            claim_hunter: 0,
            claim_task: 0,
            comms: [0; hgmp_model::comms::TALLY_WORDS],
            claim_share: 0.0,
            silent_len: 0,
            silent_gatherer: [0; MAX_SILENT],
            silent_answered: [0; MAX_SILENT],
        }
    }

    /// Name `silent` (gatherer, requests it answered first), up to [`MAX_SILENT`] of them: the
    /// rest are left out (true if some were).
    pub fn set_silent(&mut self, silent: &[(u32, u32)]) -> bool {
        let n = silent.len().min(MAX_SILENT);
        for (k, &(g, answered)) in silent[..n].iter().enumerate() {
            self.silent_gatherer[k] = g;
            self.silent_answered[k] = answered;
        }
        self.silent_len = n as u32;
        n < silent.len()
    }

    /// The gatherers named as fallen silent (gatherer, requests it answered first); a length
    /// above [`MAX_SILENT`] names the first of them.
    pub fn silent(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        let n = (self.silent_len as usize).min(MAX_SILENT);
        self.silent_gatherer[..n]
            .iter()
            .copied()
            .zip(self.silent_answered[..n].iter().copied())
    }
}

impl Default for ToWorld {
    fn default() -> Self {
        ToWorld::new(Header::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silent_gatherers_read_back_and_a_length_past_the_end_reads_what_there_is() {
        let mut m = ToWorld::default();
        assert!(!m.set_silent(&[(3, 0), (1, 2)]));
        assert_eq!(m.silent().collect::<Vec<_>>(), [(3, 0), (1, 2)]);
        let many: Vec<(u32, u32)> = (0..MAX_SILENT as u32 + 2).map(|g| (g, 1)).collect();
        assert!(m.set_silent(&many), "some left out");
        assert_eq!(m.silent().count(), MAX_SILENT);
        m.silent_len = u32::MAX;
        assert_eq!(m.silent().count(), MAX_SILENT);
    }
}
