//! The launcher's side of faults: it plays the fault schedule on the agent processes with real
//! signals between ticks (see `supervise`), restarts lost agents by their `[restart]` rule, and
//! writes what happened into the report (`faults`: every fault, detection and recovery).

use hgmp_config::faults::{Restart, RestartMode};
use hgmp_model::faults::{FaultEvent, FaultKind};
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::{Detection, FaultLog, FaultRecord, Recovery, Report};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use std::process::Child;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// One agent's process as the launcher keeps it.
pub(crate) struct AgentChild {
    pub(crate) id: AgentId,
    pub(crate) child: Child,
    /// SIGSTOPped and not continued.
    pub(crate) stopped: bool,
    pub(crate) restarts: u32,
    /// The tick at which it is to be restarted, once lost.
    pub(crate) restart_at: Option<u32>,
    /// Its current process joined the mission (before the start, or as a rejoin).
    pub(crate) joined: bool,
    /// The launcher saw its current process exit (and told the world).
    pub(crate) exit_seen: bool,
}

impl AgentChild {
    pub(crate) fn new(id: AgentId, child: Child) -> Self {
        AgentChild {
            id,
            child,
            stopped: false,
            restarts: 0,
            restart_at: None,
            joined: false,
            exit_seen: false,
        }
    }

    /// A new process for the agent (the old one is dead).
    pub(crate) fn respawn(&mut self, child: Child) {
        self.child = child;
        self.stopped = false;
        self.joined = false;
        self.exit_seen = false;
    }

    /// The exit status of its process, the first time it is seen exited.
    pub(crate) fn exited_now(&mut self) -> Option<std::process::ExitStatus> {
        if self.exit_seen {
            return None;
        }
        let status = self.child.try_wait().ok().flatten()?;
        self.exit_seen = true;
        Some(status)
    }
}

/// What the launcher did and saw, for the report.
#[derive(Default)]
pub(crate) struct Journal {
    pub(crate) events: Vec<FaultRecord>,
    /// When each executed event happened (same order as `events`).
    pub(crate) at: Vec<Instant>,
    /// (agent, tick, how, when the world said it lost it).
    pub(crate) losses: Vec<(AgentId, u32, String, Instant)>,
    /// (agent, tick, tasks recovered): the world took it in again.
    pub(crate) rejoins: Vec<(AgentId, u32, u32)>,
    /// (agent, tick): the launcher restarted it for that tick.
    pub(crate) restarts: Vec<(AgentId, u32)>,
    /// Agents restarted because they died before the mission started (results unchanged).
    pub(crate) early_restarts: Vec<AgentId>,
}

fn signal(child: &Child, s: Signal) -> Result<(), String> {
    kill(Pid::from_raw(child.id() as i32), s).map_err(|e| e.to_string())
}

/// Wait (at most 1 s) until the kernel shows `child` stopped.
fn wait_stopped(child: &Child) {
    let path = format!("/proc/{}/stat", child.id());
    let end = Instant::now() + Duration::from_secs(1);
    while Instant::now() < end {
        let stopped = std::fs::read_to_string(&path).ok().is_some_and(|s| {
            // The state is the field after the parenthesised command name.
            s.rsplit_once(") ")
                .is_some_and(|(_, rest)| rest.starts_with('T') || rest.starts_with('t'))
        });
        if stopped {
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Carry out the signal faults of one tick (`crash` and `silence` are played by the agents
/// themselves, told at their start: they are recorded here).
pub(crate) fn play(events: &[FaultEvent], children: &mut [AgentChild], journal: &mut Journal) {
    for e in events {
        let Some(c) = children.iter_mut().find(|c| c.id == e.agent) else {
            continue;
        };
        let running = matches!(c.child.try_wait(), Ok(None));
        let (executed, note) = match e.kind {
            _ if !running => (false, "the agent's process was not running".to_owned()),
            FaultKind::Kill => match signal(&c.child, Signal::SIGKILL) {
                Ok(()) => {
                    // Reaped now, so that the world sees a dead node at once.
                    let _ = c.child.wait();
                    c.stopped = false;
                    (true, String::new())
                }
                Err(why) => (false, why),
            },
            FaultKind::Stop => match signal(&c.child, Signal::SIGSTOP) {
                Ok(()) => {
                    wait_stopped(&c.child);
                    c.stopped = true;
                    (true, String::new())
                }
                Err(why) => (false, why),
            },
            FaultKind::Continue if !c.stopped => {
                (false, "the agent was not stopped (restarted since?)".into())
            }
            FaultKind::Continue => match signal(&c.child, Signal::SIGCONT) {
                Ok(()) => {
                    c.stopped = false;
                    (true, String::new())
                }
                Err(why) => (false, why),
            },
            FaultKind::Crash | FaultKind::Silence => (true, String::new()),
        };
        info!(agent = %e.agent, tick = e.tick, kind = e.kind.name(), executed, "fault");
        journal.events.push(FaultRecord {
            tick: e.tick,
            kind: e.kind.name().to_owned(),
            agent: e.agent.to_string(),
            executed,
            note,
        });
        journal.at.push(Instant::now());
    }
}

/// The world lost `id` in `tick`: decide whether (and when) to restart it; a process that is
/// still there (stopped or silent) is killed first so that it cannot come back as a twin.
pub(crate) fn lost(id: AgentId, tick: u32, restart: &Restart, children: &mut [AgentChild]) {
    let Some(c) = children.iter_mut().find(|c| c.id == id) else {
        return;
    };
    let rule = restart.rule(id);
    let exited = c.child.try_wait().ok().flatten();
    let wanted = match (rule.mode, exited) {
        (RestartMode::Never, _) => false,
        (RestartMode::OnFailure, Some(status)) => !status.success(),
        (RestartMode::OnFailure, None) | (RestartMode::Always, _) => true,
    };
    if !wanted {
        return;
    }
    if c.restarts >= rule.max {
        warn!(agent = %id, max = rule.max, "lost again: no restart left");
        return;
    }
    if exited.is_none() {
        let _ = signal(&c.child, Signal::SIGKILL);
        let _ = c.child.wait();
        c.stopped = false;
    }
    let backoff = rule
        .backoff_ticks
        .saturating_mul(1u32.checked_shl(c.restarts).unwrap_or(u32::MAX));
    c.restart_at = Some(tick.saturating_add(1).saturating_add(backoff));
}

/// Fill `report.faults` from the launcher's journal (the faults before tick `upto`) and the
/// world's detections and recoveries.
pub(crate) fn merge(report: &mut Report, journal: &Journal, upto: u32) {
    // The world's own lists are complete only at the end; the launcher heard every loss and
    // rejoin as it happened, so snapshots get them too.
    report.faults.detections = journal
        .losses
        .iter()
        .filter(|l| l.1 < upto)
        .map(|l| Detection {
            agent: l.0.to_string(),
            tick: l.1,
            how: l.2.clone(),
            after_ticks: None,
            after_ms: None,
        })
        .collect();
    report.faults.recoveries = journal
        .rejoins
        .iter()
        .filter(|r| r.1 < upto)
        .map(|r| Recovery {
            agent: r.0.to_string(),
            tick: r.1,
            how: if journal.restarts.contains(&(r.0, r.1)) {
                "restart"
            } else {
                "rejoin"
            }
            .into(),
            tasks_recovered: r.2,
        })
        .collect();
    let mut log = FaultLog {
        // Played in tick order: the faults before `upto` are a prefix.
        events: journal
            .events
            .iter()
            .take_while(|e| e.tick < upto)
            .cloned()
            .collect(),
        detections: std::mem::take(&mut report.faults.detections),
        recoveries: std::mem::take(&mut report.faults.recoveries),
        ..FaultLog::default()
    };
    let faults: Vec<usize> = (0..log.events.len())
        .filter(|&i| log.events[i].executed && log.events[i].kind != "continue")
        .collect();
    log.injected = faults.len() as u32;
    // Every loss is a detection, whether a fault of the schedule or something from outside
    // (a kill by hand) caused it; those without a cause have no `after_*`.
    log.detected = log.detections.len() as u32;
    let mut matched = vec![false; log.events.len()];
    for d in log.detections.iter_mut() {
        // The latest fault on that agent at or before the detection, not matched yet.
        let cause = faults.iter().rev().copied().find(|&i| {
            !matched[i] && log.events[i].agent == d.agent && log.events[i].tick <= d.tick
        });
        let Some(i) = cause else { continue };
        matched[i] = true;
        d.after_ticks = Some(d.tick - log.events[i].tick);
        // An agent is lost at most once in a tick.
        let seen = journal
            .losses
            .iter()
            .find(|l| l.0.to_string() == d.agent && l.1 == d.tick)
            .map(|l| l.3);
        if let Some(seen) = seen {
            let ms = seen.saturating_duration_since(journal.at[i]).as_secs_f64() * 1e3;
            d.after_ms = Some((ms * 1000.0).round() / 1000.0);
        }
    }
    for d in &log.detections {
        if log
            .recoveries
            .iter()
            .any(|r| r.agent == d.agent && r.tick > d.tick)
        {
            log.recovered += 1;
        }
    }
    report.faults = log;
}
