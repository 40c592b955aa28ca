//! What the launcher did and heard of faults: what its plan played at each tick and how the
//! signal went, the losses and rejoins the world told it of, the agents it restarted. The
//! report's `faults` are the world's (the model plays the same plan in-process); this journal
//! gives the logs and `--timings` their wall-clock part: how long each signal took to deliver.

use hgmp_model::fault_plan::Played;
use hgmp_model::messages::AgentId;
use std::time::{Duration, Instant};

/// A fault of the plan whose signal the launcher sent.
#[derive(Clone, Debug, PartialEq)]
pub struct Delivered {
    pub played: Played,
    /// False when the signal could not be sent (the process was not running, or the kernel
    /// refused): the model has the fault anyway; `note` says why.
    pub sent: bool,
    pub note: String,
    /// From asking for the signal to its outcome (a kill reaped, a stop seen stopped).
    pub took: Duration,
}

/// The world said it lost an agent, unplanned.
#[derive(Clone, Debug, PartialEq)]
pub struct Heard {
    pub agent: AgentId,
    pub tick: u32,
    /// `supervise::DEAD_NODE`, `EXITED` or `DEADLINE`, as the world said it.
    pub how: String,
    pub at: Instant,
}

/// What the launcher did and saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Journal {
    /// Every signal sent for the plan, in order.
    pub delivered: Vec<Delivered>,
    pub losses: Vec<Heard>,
    /// (agent, tick, tasks recovered): the world took it in again.
    pub rejoins: Vec<(AgentId, u32, u32)>,
    /// (agent, tick): the launcher restarted it for that tick.
    pub restarts: Vec<(AgentId, u32)>,
}

impl Journal {
    /// The `--timings` entries of the signals: `fault/KIND`, nanoseconds each.
    pub fn timings(&self) -> Vec<(String, u64)> {
        self.delivered
            .iter()
            .filter(|d| d.sent)
            .filter_map(|d| {
                let kind = d.played.fault()?.kind.name();
                Some((format!("fault/{kind}"), d.took.as_nanos() as u64))
            })
            .collect()
    }
}
