//! Phase 1 and the spawning of tasks: what each agent senses, the exclusive sensor (the
//! nearest hidden task in sight, never the same to two hunters in one tick), and where a new
//! task appears.

use super::*;

impl World {
    /// Put a new hidden task on a uniformly random free tile that holds no task and is unknown
    /// to the team (any free task-less tile if none is unknown).
    pub(super) fn spawn(&mut self) {
        let tick = self.tick;
        let ok = |w: &World, t: Tile, need_unknown: bool| {
            w.grid.is_free(t)
                && w.task_at[t as usize] == NO_TASK
                && (!need_unknown || !w.known.is_known(t, tick))
        };
        let n = self.grid.len() as u32;
        let mut chosen = None;
        // Rejection sampling is uniform over the accepted set; a bounded number of tries, then an
        // exact draw from the full candidate list.
        for _ in 0..64 {
            let t = self.rng.random_range(0..n);
            if ok(self, t, true) {
                chosen = Some(t);
                break;
            }
        }
        if chosen.is_none() {
            let mut cands: Vec<Tile> = (0..n).filter(|&t| ok(self, t, true)).collect();
            if cands.is_empty() {
                cands = (0..n).filter(|&t| ok(self, t, false)).collect();
            }
            if cands.is_empty() {
                return;
            }
            chosen = Some(cands[self.rng.random_range(0..cands.len())]);
        }
        let tile = chosen.expect("a tile was chosen");
        let id = self.tasks.len() as TaskId;
        self.tasks.push(TaskRecord {
            id,
            tile,
            state: TaskState::Hidden,
            spawned_tick: tick,
            hunt_cost: 0.0,
            share_gatherer: 0.0,
            assigned_odometer: 0.0,
        });
        self.task_at[tile as usize] = id;
        self.mission.tasks_spawned += 1;
        self.log.spawned.push(id);
    }

    /// Phase 1: sensing, the exclusive sensor's offers, and each agent's observation, in sender
    /// order.
    pub fn observe(&mut self) -> Vec<(AgentId, Observation)> {
        let mut out = Vec::with_capacity(self.bodies.len());
        self.observe_into(&mut out);
        out
    }

    /// [`World::observe`] into `out` (cleared first), which a caller may reuse tick after tick.
    pub fn observe_into(&mut self, out: &mut Vec<(AgentId, Observation)>) {
        out.clear();
        let tick = self.tick;
        self.board.clear();
        self.start_log();
        let mut offered_now: BTreeSet<TaskId> = BTreeSet::new();
        if self.planner.is_some() {
            self.plan_central();
        }
        // The central planner's hunters take nothing (it knows every task already).
        let hunters_sense = self.planner.is_none();
        for i in 0..self.bodies.len() {
            let id = self.bodies[i].id;
            // Each body's disc is stamped on the known map as it comes (nothing here reads the
            // map), in the same pass as the sensor's look at it.
            let offered = match id.role {
                Role::Hunter | Role::Generalist
                    if self.bodies[i].alive
                        && !self.bodies[i].absent
                        && self.bodies[i].holding.is_none()
                        && (hunters_sense || id.role == Role::Generalist) =>
                {
                    self.sense(i, &offered_now, tick)
                }
                _ => {
                    let disc = self.discs.of(id.role);
                    self.known
                        .see_disc(&self.grid, disc, self.bodies[i].tile, tick);
                    None
                }
            };
            if let Some(s) = offered {
                offered_now.insert(s.task);
                let b = &mut self.bodies[i];
                let cost = b.odometer - b.mark;
                b.mark = b.odometer;
                b.holding = Some(s.task);
                let odometer = b.odometer;
                let t = &mut self.tasks[s.task as usize];
                t.hunt_cost = cost;
                t.state = match id.role {
                    Role::Hunter => TaskState::Held { hunter: id.index },
                    _ => {
                        t.assigned_odometer = odometer;
                        TaskState::Assigned { agent: id }
                    }
                };
            }
            let b = &mut self.bodies[i];
            // An absent agent reads nothing: what it is told waits for its return.
            let keep = b.absent;
            out.push((
                id,
                Observation {
                    tick,
                    tile: b.tile,
                    odometer: b.odometer,
                    since_gather: if id.role == Role::Hunter {
                        0.0
                    } else {
                        b.odometer - b.mark
                    },
                    offered,
                    gathered: if keep {
                        Vec::new()
                    } else {
                        std::mem::take(&mut b.gathered_last_tick)
                    },
                    recovered: if keep {
                        Vec::new()
                    } else {
                        std::mem::take(&mut b.recovered)
                    },
                    settled: if keep {
                        Vec::new()
                    } else {
                        std::mem::take(&mut b.settled)
                    },
                    assigned: if keep {
                        Vec::new()
                    } else {
                        std::mem::take(&mut b.assigned)
                    },
                },
            ));
        }
    }

    /// Agent `i`'s sensing at `tick`: its disc marked on the known map, and in the same pass
    /// the nearest hidden task in it (ties: lower task id) that is not on its blacklist and
    /// was not offered to a lower-id agent this tick.
    pub(super) fn sense(
        &mut self,
        i: usize,
        taken: &BTreeSet<TaskId>,
        tick: u32,
    ) -> Option<Sighting> {
        let World {
            bodies,
            discs,
            blacklist,
            known,
            grid,
            task_at,
            tasks,
            ..
        } = self;
        let b = &bodies[i];
        let disc = discs.of(b.id.role);
        let black = (b.id.role == Role::Hunter).then(|| &blacklist[b.id.index as usize]);
        let mut best: Option<(f64, TaskId, Tile)> = None;
        // Ascending tiles, row by row; most rows hold no task.
        known.see_disc_and(grid, disc, b.tile, tick, |a, e| {
            let row = &task_at[a..e];
            let n = row.len();
            if (4..=8).contains(&n) && row[..4] == [NO_TASK; 4] && row[n - 4..] == [NO_TASK; 4] {
                return;
            }
            for (t, &task) in (a as Tile..).zip(row) {
                if task == NO_TASK
                    || tasks[task as usize].state != TaskState::Hidden
                    || taken.contains(&task)
                {
                    continue;
                }
                if black.is_some_and(|bl| bl.contains(&task)) {
                    continue;
                }
                let d = grid.euclid(b.tile, t);
                if best.is_none_or(|(bd, bt, _)| d < bd || (d == bd && task < bt)) {
                    best = Some((d, task, t));
                }
            }
        });
        best.map(|(_, task, tile)| Sighting { task, tile })
    }
}
