//! What the launcher did and heard of faults, and how it goes into the report (`faults`: every
//! fault played, the world's detections and recoveries, what caused each and how long the world
//! took to see it). The times are those the launcher's loop gave with its events.

use hgmp_model::faults::{FaultEvent, FaultKind};
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::{Detection, FaultLog, FaultRecord, Recovery, Report};
use std::time::Instant;

/// A fault of the schedule as it was played.
#[derive(Clone, Debug, PartialEq)]
pub struct Played {
    pub fault: FaultEvent,
    /// False when it could not be carried out; `note` says why.
    pub executed: bool,
    pub note: String,
    pub at: Instant,
}

/// The world said it lost an agent.
#[derive(Clone, Debug, PartialEq)]
pub struct Heard {
    pub agent: AgentId,
    pub tick: u32,
    /// `supervise::DEAD_NODE`, `EXITED` or `DEADLINE`, as the world said it.
    pub how: String,
    pub at: Instant,
}

/// What the launcher did and saw, for the report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Journal {
    /// Every fault played, in the schedule's order (which is tick order).
    pub faults: Vec<Played>,
    pub losses: Vec<Heard>,
    /// (agent, tick, tasks recovered): the world took it in again.
    pub rejoins: Vec<(AgentId, u32, u32)>,
    /// (agent, tick): the launcher restarted it for that tick.
    pub restarts: Vec<(AgentId, u32)>,
}

impl Journal {
    /// Fill `report.faults` from this journal: the faults, losses and rejoins before tick
    /// `upto` (the world's own lists are complete only at the end; the launcher heard every
    /// loss and rejoin as it happened, so snapshots get them too).
    pub fn merge_into(&self, report: &mut Report, upto: u32) {
        let mut log = FaultLog {
            events: self
                .faults
                .iter()
                .take_while(|p| p.fault.tick < upto)
                .map(record)
                .collect(),
            detections: self.detections(upto),
            recoveries: self.recoveries(upto),
            ..FaultLog::default()
        };
        let injected: Vec<usize> = (0..log.events.len())
            .filter(|&i| {
                self.faults[i].executed && self.faults[i].fault.kind != FaultKind::Continue
            })
            .collect();
        log.injected = injected.len() as u32;
        // Every loss is a detection, whether a fault of the schedule or something from outside
        // (a kill by hand) caused it; those without a cause have no `after_*`.
        log.detected = log.detections.len() as u32;
        self.find_causes(&mut log.detections, &injected, upto);
        log.recovered = log
            .detections
            .iter()
            .filter(|d| {
                log.recoveries
                    .iter()
                    .any(|r| r.agent == d.agent && r.tick > d.tick)
            })
            .count() as u32;
        report.faults = log;
    }

    fn losses_before(&self, upto: u32) -> impl Iterator<Item = &Heard> {
        self.losses.iter().filter(move |l| l.tick < upto)
    }

    fn detections(&self, upto: u32) -> Vec<Detection> {
        self.losses_before(upto)
            .map(|l| Detection {
                agent: l.agent.to_string(),
                tick: l.tick,
                how: l.how.clone(),
                after_ticks: None,
                after_ms: None,
            })
            .collect()
    }

    fn recoveries(&self, upto: u32) -> Vec<Recovery> {
        self.rejoins
            .iter()
            .filter(|r| r.1 < upto)
            .map(|&(agent, tick, recovered)| Recovery {
                agent: agent.to_string(),
                tick,
                how: if self.restarts.contains(&(agent, tick)) {
                    "restart"
                } else {
                    "rejoin"
                }
                .into(),
                tasks_recovered: recovered,
            })
            .collect()
    }

    /// Match each detection (the losses before `upto`, in order) with the latest injected
    /// fault on that agent at or before it not matched yet, and say how long it took.
    fn find_causes(&self, detections: &mut [Detection], injected: &[usize], upto: u32) {
        let mut matched = vec![false; self.faults.len()];
        for (d, loss) in detections.iter_mut().zip(self.losses_before(upto)) {
            let cause = injected.iter().rev().copied().find(|&i| {
                let f = &self.faults[i].fault;
                !matched[i] && f.agent == loss.agent && f.tick <= loss.tick
            });
            let Some(i) = cause else { continue };
            matched[i] = true;
            d.after_ticks = Some(loss.tick - self.faults[i].fault.tick);
            // An agent is lost at most once in a tick: the first loss heard of it then.
            let seen = self
                .losses
                .iter()
                .find(|l| l.agent == loss.agent && l.tick == loss.tick)
                .map(|l| l.at);
            if let Some(seen) = seen {
                let ms = seen
                    .saturating_duration_since(self.faults[i].at)
                    .as_secs_f64()
                    * 1e3;
                d.after_ms = Some((ms * 1000.0).round() / 1000.0);
            }
        }
    }
}

fn record(p: &Played) -> FaultRecord {
    FaultRecord {
        tick: p.fault.tick,
        kind: p.fault.kind.name().to_owned(),
        agent: p.fault.agent.to_string(),
        executed: p.executed,
        note: p.note.clone(),
    }
}
