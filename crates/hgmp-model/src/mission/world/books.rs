//! The books: gamma_t and C_t, the per-tick digest, the task-state invariant, the report and
//! the task tally.

use super::*;
use crate::ground::params::AuthorsCount;

impl World {
    /// gamma_t and C_t so far.
    pub(super) fn totals(&self) -> (u32, f64) {
        let (mut ch, mut cg, mut gamma) = (0.0, 0.0, 0);
        for b in &self.bodies {
            match b.id.role {
                Role::Hunter => ch += b.book.cost,
                Role::Gatherer => {
                    cg += b.book.cost;
                    gamma += b.book.tasks;
                }
                Role::Generalist => {
                    cg += b.book.distance;
                    gamma += b.book.tasks;
                }
            }
        }
        (
            gamma,
            self.params.rho_hunter * ch + self.params.rho_gatherer * cg,
        )
    }

    /// A digest of the world state (tick, positions, odometers, holds, task states): two runs
    /// that agree on every tick's digest took the same course. FNV-1a, stable across platforms.
    pub fn digest(&self) -> u64 {
        let mut h = Fnv::default();
        h.u64(self.tick as u64);
        for b in &self.bodies {
            h.u64(b.tile as u64);
            h.u64(b.odometer.to_bits());
            h.u64(b.holding.map_or(u64::MAX, |t| t as u64));
            h.u64(b.book.tasks as u64);
        }
        for t in &self.tasks {
            h.u64(t.tile as u64);
            h.u64(match t.state {
                TaskState::Hidden => 0,
                TaskState::Held { hunter } => 1 << 32 | hunter as u64,
                TaskState::Assigned { agent } => {
                    2 << 32 | (agent.role as u64) << 24 | agent.index as u64
                }
                TaskState::Gathered => 3 << 32,
            });
        }
        h.0
    }

    /// Check the task-state invariant; the description of the first violation if any.
    pub fn check_invariant(&self) -> Result<(), String> {
        let mut live = 0;
        for t in &self.tasks {
            let at = self.task_at[t.tile as usize];
            match t.state {
                TaskState::Gathered => {
                    if at == t.id {
                        return Err(format!(
                            "gathered task {} still occupies tile {}",
                            t.id, t.tile
                        ));
                    }
                    continue;
                }
                _ if at != t.id => {
                    return Err(format!("task {} is not on its tile {}", t.id, t.tile));
                }
                TaskState::Held { .. } | TaskState::Assigned { .. } => {
                    let holder = match t.state {
                        TaskState::Held { hunter } => Some(AgentId::hunter(hunter)),
                        TaskState::Assigned { agent } if agent.role == Role::Generalist => {
                            Some(agent)
                        }
                        _ => None,
                    };
                    if let Some(a) = holder
                        && self.slot(a).map(|i| self.bodies[i].holding) != Some(Some(t.id))
                    {
                        return Err(format!(
                            "task {} is {:?}, but {a} does not hold it",
                            t.id, t.state
                        ));
                    }
                }
                _ => {}
            }
            live += 1;
        }
        for b in &self.bodies {
            if let Some(task) = b.holding {
                let expected = match b.id.role {
                    Role::Hunter => TaskState::Held { hunter: b.id.index },
                    _ => TaskState::Assigned { agent: b.id },
                };
                if self.tasks[task as usize].state != expected {
                    return Err(format!(
                        "{} holds task {task}, whose state is {:?}",
                        b.id, self.tasks[task as usize].state
                    ));
                }
            }
        }
        if self.params.perpetual && live != self.params.tasks as usize && self.spawn_queue == 0 {
            return Err(format!(
                "{live} tasks exist, expected {}",
                self.params.tasks
            ));
        }
        Ok(())
    }

    /// The mission's report so far.
    pub fn report(&self) -> Report {
        let p = &self.params;
        let (gamma, cost_total) = self.totals();
        let mut m = self.mission.clone();
        m.ticks = self.tick;
        m.comms = Some(self.comms.report(self.voided));
        m.allocation = self.allocation_report();
        m.gamma_t = gamma;
        m.cost_total = cost_total;
        m.eta_t = effectiveness(gamma, cost_total);
        m.board_wait_mean = if m.agreements == 0 {
            0.0
        } else {
            self.board_wait_total as f64 / m.agreements as f64
        };
        let tau_max = p.iterations as f64;
        // What the authors' score counts: their code's "gathered" is the agreements.
        let agreements =
            p.authors_count == AuthorsCount::Agreements && p.scheme == Scheme::HunterGatherer;
        if agreements {
            m.authors_count = Some("agreements".into());
        }
        let mut agents = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            let (cost, unattributed) = match b.id.role {
                Role::Hunter => (b.book.cost, b.book.distance - b.book.cost),
                Role::Gatherer => (b.book.cost, b.odometer - b.mark),
                Role::Generalist => (b.book.distance, 0.0),
            };
            match b.id.role {
                Role::Hunter => {
                    m.distance_hunters += b.book.distance;
                    m.unattributed_hunter_distance += unattributed;
                    m.incentive_hunters += b.book.incentive;
                }
                Role::Gatherer => {
                    m.distance_gatherers += b.book.distance;
                    m.incentive_gatherers += b.book.incentive;
                }
                Role::Generalist => m.distance_generalists += b.book.distance,
            }
            agents.push(AgentReport {
                role: b.id.role,
                id: b.id.index,
                tasks: b.book.tasks,
                cost,
                eta: effectiveness(b.book.tasks, cost),
                distance: b.book.distance,
                unattributed,
                incentive: b.book.incentive,
                utility: b.book.utility,
                authors_score: if b.book.distance > 0.0 {
                    let count = match b.id.role {
                        Role::Gatherer if agreements => b.agreed,
                        _ => b.book.tasks,
                    };
                    tau_max / b.book.distance * count as f64
                } else {
                    0.0
                },
                alive: b.alive,
                lost_at: b.lost_at,
                rejoined_at: b.rejoined_at,
            });
        }
        let ratio = if p.rho_gatherer > 0.0 {
            p.rho_hunter / p.rho_gatherer
        } else {
            0.0
        };
        let (nh, ng, ch, cg) = match p.scheme {
            Scheme::HunterGatherer => (
                p.hunters,
                p.gatherers,
                m.distance_hunters,
                m.distance_gatherers,
            ),
            Scheme::SingleType => (0, p.generalists, 0.0, m.distance_generalists),
        };
        let denom = (ratio * nh as f64 + ng as f64) * tau_max;
        let counted = if agreements { m.agreements } else { gamma };
        m.authors_score = if denom > 0.0 {
            (1.0 - (cg + ratio * ch) / denom) * counted as f64
        } else {
            0.0
        };
        let tasks = self.tally();
        Report {
            mission: m,
            agents,
            tasks,
            faults: self.fault_log(),
            complete: self.finished(),
            degraded: Vec::new(),
        }
    }

    /// Where every task is, and how many are lost or counted twice.
    pub fn tally(&self) -> TaskTally {
        let mut t = TaskTally {
            total: self.tasks.len() as u32,
            ..TaskTally::default()
        };
        let mut holders = vec![0u32; self.tasks.len()];
        for b in &self.bodies {
            if let Some(task) = b.holding
                && let Some(h) = holders.get_mut(task as usize)
            {
                *h += 1;
            }
        }
        for task in &self.tasks {
            let on_tile = self.task_at[task.tile as usize] == task.id;
            let valid = match task.state {
                TaskState::Hidden => {
                    t.hidden += 1;
                    on_tile
                }
                TaskState::Held { hunter } => {
                    t.held += 1;
                    on_tile
                        && self
                            .slot(AgentId::hunter(hunter))
                            .is_some_and(|i| self.bodies[i].holding == Some(task.id))
                }
                TaskState::Assigned { agent } => {
                    t.assigned += 1;
                    on_tile
                        && self.slot(agent).is_some_and(|i| {
                            let b = &self.bodies[i];
                            let holds =
                                agent.role != Role::Generalist || b.holding == Some(task.id);
                            holds && (b.alive || b.suspended_since.is_some())
                        })
                }
                TaskState::Gathered => {
                    t.gathered += 1;
                    !on_tile
                }
            };
            if !valid {
                t.lost += 1;
            }
            if holders[task.id as usize] > 1 {
                t.duplicated += holders[task.id as usize] - 1;
            }
        }
        t.duplicated += self.mission.gathered.saturating_sub(t.gathered);
        t.invariant_breaks = self.invariant_breaks;
        t
    }
}
