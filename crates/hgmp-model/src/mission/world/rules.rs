//! What the world accepts from agents, phase by phase: announcements and drops (phase 2),
//! negotiation reports (phase 4), steps and gathering (phase 5), and the end of a tick.

use super::*;

impl World {
    /// Phase 2: a hunter's announcement (the world keeps the board for the books and observers).
    pub fn handle_announcement(&mut self, a: &Announcement) -> Result<(), ProtocolError> {
        let ok = self
            .slot(AgentId::hunter(a.hunter))
            .is_some_and(|i| self.bodies[i].holding == Some(a.task))
            && self
                .tasks
                .get(a.task as usize)
                .is_some_and(|t| t.tile == a.tile);
        if !ok {
            return self.refuse(ProtocolError::StaleTask {
                what: "announcement",
                task: a.task,
            });
        }
        self.board.push(*a);
        Ok(())
    }

    /// Phase 2: a hunter gives its task up; it becomes hidden again, and that hunter will not be
    /// offered it again.
    pub fn handle_drop(&mut self, d: &Drop) -> Result<(), ProtocolError> {
        let Some(i) = self.slot(AgentId::hunter(d.hunter)) else {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "drop",
                agent: AgentId::hunter(d.hunter),
            });
        };
        if self.bodies[i].holding != Some(d.task) {
            return self.refuse(ProtocolError::StaleTask {
                what: "drop",
                task: d.task,
            });
        }
        self.bodies[i].holding = None;
        self.tasks[d.task as usize].state = TaskState::Hidden;
        self.blacklist[d.hunter as usize].insert(d.task);
        self.mission.dropped_tasks += 1;
        self.log.drops.push(*d);
        match d.reason {
            DropReason::Unprofitable => self.mission.dropped_unprofitable += 1,
            DropReason::Patience => self.mission.dropped_patience += 1,
        }
        Ok(())
    }

    /// Phase 4: how a hunter's negotiation ended; an agreement assigns the task.
    pub fn handle_report(&mut self, r: &NegotiationReport) -> Result<(), ProtocolError> {
        let Some(hi) = self.slot(AgentId::hunter(r.hunter)) else {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "report",
                agent: AgentId::hunter(r.hunter),
            });
        };
        if self.bodies[hi].holding != Some(r.task) {
            return self.refuse(ProtocolError::StaleTask {
                what: "negotiation report",
                task: r.task,
            });
        }
        if let Some(a) = &r.agreement {
            if self.slot(AgentId::gatherer(a.gatherer)).is_none() {
                return self.refuse(ProtocolError::UnknownAgent {
                    what: "agreement",
                    agent: AgentId::gatherer(a.gatherer),
                });
            }
            // Each share in [0, 1], and together all of I_ex (SPEC section 4: P^h + P^g = 1).
            let shares_ok = [a.share_hunter, a.share_gatherer]
                .iter()
                .all(|s| s.is_finite() && (0.0..=1.0).contains(s))
                && (a.share_hunter + a.share_gatherer - 1.0).abs() <= SHARE_SUM_TOLERANCE;
            if !shares_ok {
                return self.refuse(ProtocolError::BadShare {
                    what: "agreement",
                    value: a.share_hunter,
                });
            }
            if a.task != r.task || a.hunter != r.hunter || !r.participants.contains(&a.gatherer) {
                return self.refuse(ProtocolError::BadAgreement { task: a.task });
            }
        }
        match r.kind {
            NegotiationKind::Bargain => self.mission.bargains += 1,
            NegotiationKind::Auction => self.mission.auctions += 1,
            // A claim is not negotiated: the world books it from the gatherer's step.
            NegotiationKind::Claim => {
                return self.refuse(ProtocolError::BadAgreement { task: r.task });
            }
        }
        self.mission.offers_sent += r.offers_sent as u32;
        self.mission.rejected_offers += r.offers_rejected as u32;
        let Some(a) = r.agreement else {
            if r.kind == NegotiationKind::Auction {
                self.mission.failed_auctions += 1;
            }
            return Ok(());
        };
        if !self.params.comms.is_perfect() {
            // The world is the notary: the gatherer must report it too (SPEC section 12).
            self.notary.hunter_says(a, self.tick);
            return Ok(());
        }
        self.book_agreement(a);
        Ok(())
    }

    /// Assign the task of agreement `a` (checked) to its gatherer and book the hunter's side.
    pub(super) fn book_agreement(&mut self, a: Agreement) {
        let (Some(hi), Some(gi)) = (
            self.slot(AgentId::hunter(a.hunter)),
            self.slot(AgentId::gatherer(a.gatherer)),
        ) else {
            return;
        };
        if !self.bodies[gi].alive {
            // A negotiation with a lost party ends without agreement; the hunter believes it
            // sold the task, so the task goes back to hidden rather than stay held by nobody.
            self.bodies[hi].holding = None;
            self.tasks[a.task as usize].state = TaskState::Hidden;
            self.mission.tasks_returned += 1;
            return;
        }
        let odometer = self.bodies[gi].odometer;
        let task = &mut self.tasks[a.task as usize];
        task.state = TaskState::Assigned {
            agent: AgentId::gatherer(a.gatherer),
        };
        task.share_gatherer = a.share_gatherer;
        task.assigned_odometer = odometer;
        let hunt_cost = task.hunt_cost;
        let first_posted = self
            .board
            .iter()
            .find(|p| p.task == a.task)
            .map_or(self.tick, |p| p.first_posted);
        let wait = self.tick - first_posted.min(self.tick);
        self.board_wait_total += wait as u64;
        self.mission.board_wait_max = self.mission.board_wait_max.max(wait);
        self.mission.agreements += 1;
        self.log.agreements.push(a);
        let reasoner = self.hunter_reasoner;
        let h = &mut self.bodies[hi];
        h.holding = None;
        h.book.tasks += 1;
        h.book.cost += hunt_cost;
        h.book.incentive += reasoner.earned(a.share_hunter);
        h.book.utility += reasoner.utility(a.share_hunter, hunt_cost);
    }

    pub(super) fn refuse(&mut self, e: ProtocolError) -> Result<(), ProtocolError> {
        self.mission.invalid_messages += 1;
        Err(e)
    }

    /// Phase 5: apply an agent's steps. An illegal step (not adjacent, blocked, beyond the
    /// agent's speed) ends the move there and is refused. Gatherers and generalists gather an
    /// assigned task of theirs when they stand on it.
    pub fn handle_step(&mut self, id: AgentId, step: &Step) -> Result<(), ProtocolError> {
        let Some(i) = self.slot(id) else {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "step",
                agent: id,
            });
        };
        let speed = match id.role {
            Role::Hunter => self.params.speed_hunter,
            Role::Gatherer => self.params.speed_gatherer,
            Role::Generalist => self.params.speed_generalist,
        } as usize;
        if !self.bodies[i].alive || self.bodies[i].absent {
            return self.refuse(ProtocolError::UnknownAgent {
                what: "step of a lost or absent agent",
                agent: id,
            });
        }
        if self.bodies[i].stepped == Some(self.tick) {
            return self.refuse(ProtocolError::Duplicate { from: id });
        }
        self.bodies[i].stepped = Some(self.tick);
        if let Some(t) = &step.tally {
            self.comms.add(t);
        }
        if let Some(c) = step.claim {
            let claims = self.params.route() == TaskRoute::Claims;
            if id.role == Role::Gatherer && claims {
                // Refused claims are counted in the report's `allocation`, not as invalid.
                let _ = self.handle_claim(id.index, c);
            } else if id.role == Role::Gatherer && !self.params.comms.is_perfect() {
                self.notary.gatherer_says(id.index, c, self.tick);
            } else {
                self.mission.invalid_messages += 1;
            }
        }
        let holding = id.role == Role::Hunter && self.bodies[i].holding.is_some();
        self.try_gather(i);
        let mut refused = None;
        for (k, &t) in step.tiles.iter().enumerate() {
            let cost = if k < speed && !holding {
                self.grid.step_cost(self.bodies[i].tile, t)
            } else {
                None
            };
            let Some(cost) = cost else {
                refused = Some(ProtocolError::IllegalStep {
                    agent: id,
                    from: self.bodies[i].tile,
                    to: t,
                });
                break;
            };
            let b = &mut self.bodies[i];
            b.tile = t;
            b.odometer += cost;
            b.book.distance += cost;
            self.try_gather(i);
        }
        match refused {
            Some(e) => self.refuse(e),
            None => Ok(()),
        }
    }

    pub(super) fn try_gather(&mut self, i: usize) {
        let b = &self.bodies[i];
        if b.id.role == Role::Hunter {
            return;
        }
        let task = self.task_at[b.tile as usize];
        if task == NO_TASK
            || self.tasks[task as usize].state != (TaskState::Assigned { agent: b.id })
        {
            return;
        }
        let t = &mut self.tasks[task as usize];
        t.state = TaskState::Gathered;
        self.task_at[t.tile as usize] = NO_TASK;
        let b = &mut self.bodies[i];
        let leg = b.odometer - b.mark;
        let cost = match (b.id.role, self.params.gatherer_cost_model) {
            (Role::Gatherer, CostModel::Cumulative) => b.odometer - t.assigned_odometer,
            _ => leg,
        };
        b.mark = b.odometer;
        b.book.tasks += 1;
        b.gathered_last_tick.push(task);
        self.log.gathered.push((b.id, task));
        if b.id.role == Role::Gatherer {
            let r = self.gatherer_reasoner;
            b.book.cost += cost;
            b.book.incentive += r.earned(t.share_gatherer);
            b.book.utility += r.utility(t.share_gatherer, cost);
        } else {
            b.holding = None;
        }
        self.mission.gathered += 1;
        self.spawn_queue += 1;
    }

    /// Phase 5 ends: respawn what was gathered, record eta_t, advance the tick.
    pub fn end_tick(&mut self) {
        if !self.params.comms.is_perfect() {
            self.settle_agreements();
        }
        if self.params.perpetual {
            for _ in 0..std::mem::take(&mut self.spawn_queue) {
                self.spawn();
            }
        }
        self.spawn_queue = 0;
        self.expire_windows();
        if self.checking && self.check_invariant().is_err() {
            self.invariant_breaks += 1;
        }
        let (gamma, cost) = self.totals();
        self.mission.eta_t_per_tick.push(effectiveness(gamma, cost));
        self.tick += 1;
    }
}
