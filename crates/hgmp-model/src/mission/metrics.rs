//! The metrics of SPEC section 9: per-agent books, mission totals, eta_t over the mission, and
//! the authors' own score. The world keeps the books; `Report` is what comes out of a mission.

pub use crate::ground::comms::{CommsReport, MessageCounts};
use crate::ground::ids::{AgentId, Role};

use serde::{Deserialize, Deserializer, Serialize};

/// gamma / cost, with 0 for an agent that did nothing (not NaN). A positive count at zero cost
/// is infinite, which the JSON report writes as `null`.
pub fn effectiveness(count: u32, cost: f64) -> f64 {
    if count == 0 { 0.0 } else { count as f64 / cost }
}

/// One agent's running books.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct AgentBook {
    /// Hunters: agreements; gatherers and generalists: tasks gathered.
    pub tasks: u32,
    /// Sum of the booked costs c^h or c^g of those tasks (generalists: their whole distance).
    pub cost: f64,
    pub distance: f64,
    /// Incentives earned: I + P I_ex per task.
    pub incentive: f64,
    /// Utilities (eq. 5) of those tasks with their booked costs.
    pub utility: f64,
}

/// JSON writes an infinite eta as `null`; read it back as infinity.
fn nullable<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

fn nullables<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::INFINITY))
        .collect())
}

/// One agent's line of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentReport {
    pub role: Role,
    pub id: u32,
    pub tasks: u32,
    pub cost: f64,
    #[serde(deserialize_with = "nullable")]
    pub eta: f64,
    pub distance: f64,
    /// Hunters: distance not attributed to an agreed task (dropped tasks, and after the last
    /// detection). Gatherers: distance moved since their last gather.
    pub unattributed: f64,
    pub incentive: f64,
    pub utility: f64,
    /// The authors' per-agent score: tau_max / distance * count (0 when it did not move).
    pub authors_score: f64,
    /// False if the runtime lost the agent (its process died or stopped answering) and it was
    /// not back at the end.
    #[serde(default = "yes")]
    pub alive: bool,
    /// The tick in which the runtime last lost it (none: never lost).
    #[serde(default)]
    pub lost_at: Option<u32>,
    /// The tick from which it last took part again after a loss (none: never rejoined).
    #[serde(default)]
    pub rejoined_at: Option<u32>,
}

/// Mission totals.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    pub scheme: String,
    pub seed: u64,
    pub ticks: u32,
    /// gamma_t (eq. 15): tasks gathered.
    pub gamma_t: u32,
    /// C_t (eq. 14): rho-weighted booked costs.
    pub cost_total: f64,
    /// eta_t = gamma_t / C_t (eq. 16).
    #[serde(deserialize_with = "nullable")]
    pub eta_t: f64,
    /// eta_t at the end of every tick (for the convergence figure).
    #[serde(deserialize_with = "nullables")]
    pub eta_t_per_tick: Vec<f64>,
    pub gathered: u32,
    pub agreements: u32,
    pub bargains: u32,
    pub auctions: u32,
    pub offers_sent: u32,
    pub rejected_offers: u32,
    /// Auctions whose price did not reach the hunter's reserve (or with too few valid bids).
    pub failed_auctions: u32,
    pub dropped_tasks: u32,
    pub dropped_unprofitable: u32,
    pub dropped_patience: u32,
    pub tasks_spawned: u32,
    /// Agents the runtime reported lost (dead or silent), and the tasks they held, were
    /// assigned or had claimed, which went back to `hidden`.
    pub agents_lost: u32,
    pub tasks_returned: u32,
    /// Lost agents that came back (restarted or resumed), and the tasks gatherers got back
    /// within the recovery window.
    pub agents_rejoined: u32,
    pub tasks_recovered: u32,
    pub distance_hunters: f64,
    pub distance_gatherers: f64,
    pub distance_generalists: f64,
    pub unattributed_hunter_distance: f64,
    /// Ticks from a task's first announcement to its agreement.
    pub board_wait_mean: f64,
    pub board_wait_max: u32,
    /// The authors' mission score: (1 - (C_g + r C_h) / ((r n_h + n_g) tau_max)) gamma_t, with
    /// r = rho_h / rho_g and C_h, C_g the distances moved by each team; with
    /// `authors_count` the agreements in place of gamma_t.
    pub authors_score: f64,
    /// `agreements` when the authors' scores count agreements (their code's "gathered",
    /// `metrics.authors_count`), the mission's and the gatherers'; absent: tasks gathered.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub authors_count: Option<String>,
    pub incentive_hunters: f64,
    pub incentive_gatherers: f64,
    /// Messages the world refused (wrong state, unknown ids, bad values).
    pub invalid_messages: u32,
    /// The negotiation's messages (SPEC section 12), on every network: on a perfect one
    /// nothing is lost, late or out of range. Absent only in reports written before it was
    /// counted there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comms: Option<CommsReport>,
    /// The allocator and what its claims came to, when it is not the paper's scheme (absent
    /// with the default, so that those reports are the same bytes as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allocation: Option<AllocationReport>,
}

/// What an allocator other than the paper's scheme did (the report's `mission.allocation`):
/// the same fields for every allocator, so that missions can be compared by them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AllocationReport {
    /// `allocator` as configured.
    pub allocator: String,
    /// Tasks booked to a gatherer (claims, auctions, the planner's assignments).
    pub booked: u32,
    /// Claims the world received, and those it refused, by why.
    pub claims: u32,
    pub refused_not_announced: u32,
    pub refused_no_room: u32,
    pub refused_taken: u32,
    pub refused_bad_share: u32,
}

/// Where every task is at the end, and whether any is lost or counted twice (SPEC section 8:
/// both must be 0, through every fault).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TaskTally {
    /// Every task that existed (the first ones and the respawned).
    pub total: u32,
    pub hidden: u32,
    pub held: u32,
    pub assigned: u32,
    pub gathered: u32,
    /// Tasks in no valid state: off their tile, held or assigned by an agent that does not
    /// have them, or waiting for a lost gatherer past the recovery window.
    pub lost: u32,
    /// Gathers counted beyond the gathered tasks, and tasks that two agents have at once.
    pub duplicated: u32,
    /// Ticks at whose end the world's task-state invariant check failed (checked every tick by
    /// `hgmp run` and the world process; not by experiments, where it stays 0).
    pub invariant_breaks: u32,
}

/// A fault of the schedule as the model played it at its tick (`kill`, `stop`, ...): the same
/// in-process and as processes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultRecord {
    pub tick: u32,
    /// `kill`, `stop`, `continue`, `crash`, `silence` or `rejoin`.
    pub kind: String,
    pub agent: String,
    /// False when it changed nothing (a kill of an agent lost already, say); `note` says why.
    pub executed: bool,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

/// The world lost an agent. No wall-clock figure: how long the runtime took to see a death is
/// in `hgmp run --timings`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    pub agent: String,
    pub tick: u32,
    /// `plan` (a fault of the schedule, marked at its tick), or how the runtime saw an
    /// unplanned loss: `dead-node`, `exited`, `deadline` (phases missed in a row).
    pub how: String,
    /// Ticks since the fault that caused it: 0 for a planned loss, none for an unplanned one.
    pub after_ticks: Option<u32>,
}

/// A lost agent came back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recovery {
    pub agent: String,
    pub tick: u32,
    /// `restart` (its restart rule or a `rejoin` fault) or `rejoin` (by itself: resumed, or
    /// restarted by hand).
    pub how: String,
    /// Tasks it got back (gatherers within the recovery window).
    pub tasks_recovered: u32,
}

/// The faults of a mission and what became of them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FaultLog {
    /// Faults carried out (`continue` and `rejoin` are not counted: they end one).
    pub injected: u32,
    /// Losses: planned ones and those the runtime found.
    pub detected: u32,
    /// Losses after which the agent came back.
    pub recovered: u32,
    pub events: Vec<FaultRecord>,
    pub detections: Vec<Detection>,
    pub recoveries: Vec<Recovery>,
}

/// The whole result of a mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub mission: MissionReport,
    pub agents: Vec<AgentReport>,
    #[serde(default)]
    pub tasks: TaskTally,
    #[serde(default)]
    pub faults: FaultLog,
    /// False for the report of a mission that was interrupted (Ctrl-C, the world killed):
    /// what was measured up to `mission.ticks`.
    #[serde(default = "yes")]
    pub complete: bool,
    /// Why this mission's results may differ from the in-process run of the same config and
    /// seed (agents lost, phase deadlines missed, answers that never came), one line each;
    /// empty when nothing of the kind happened. The in-process engine never degrades.
    #[serde(default)]
    pub degraded: Vec<String>,
}

fn yes() -> bool {
    true
}

impl Report {
    pub fn agent(&self, id: AgentId) -> Option<&AgentReport> {
        self.agents
            .iter()
            .find(|a| a.role == id.role && a.id == id.index)
    }
}
