//! Agents the runtime lost and took back: returning their tasks, recovery windows for a
//! lost gatherer's assigned tasks, rejoins with the tasks handed back.

use super::*;

impl World {
    /// The runtime lost an agent (it died or stopped answering): it is offered nothing and
    /// moves no more; the task a hunter held and a generalist's claim go back to `hidden` at
    /// once (SPEC section 8). A gatherer's assigned tasks wait `recovery_window` ticks for it
    /// to rejoin, then go back to `hidden` too (at once with a window of 0). Returns the tasks
    /// returned now. Calling it again does nothing.
    pub fn handle_agent_lost(&mut self, id: AgentId) -> Vec<TaskId> {
        let Some(i) = self.slot(id) else {
            return Vec::new();
        };
        if !self.bodies[i].alive {
            return Vec::new();
        }
        let b = &mut self.bodies[i];
        b.alive = false;
        b.lost_at = Some(self.tick);
        b.holding = None;
        b.recovered.clear();
        self.mission.agents_lost += 1;
        self.log.lost.push(id);
        if id.role == Role::Gatherer && self.params.recovery_window > 0 {
            b.suspended_since = Some(self.tick);
            return Vec::new();
        }
        self.return_tasks(id)
    }

    /// Every task held by, assigned to or claimed by `id` goes back to `hidden`.
    pub(super) fn return_tasks(&mut self, id: AgentId) -> Vec<TaskId> {
        let mut returned = Vec::new();
        for t in &mut self.tasks {
            let theirs = match t.state {
                TaskState::Held { hunter } => id == AgentId::hunter(hunter),
                TaskState::Assigned { agent } => agent == id,
                _ => false,
            };
            if theirs {
                t.state = TaskState::Hidden;
                returned.push(t.id);
            }
        }
        self.mission.tasks_returned += returned.len() as u32;
        returned
    }

    /// A lost agent is back (restarted, or resumed after it was given up on) with a fresh
    /// state, from the next observation on. A gatherer back within the recovery window gets
    /// the tasks still assigned to it in that observation (`Observation::recovered`). Returns
    /// those tasks; refused for an agent that is not lost.
    pub fn handle_agent_rejoined(&mut self, id: AgentId) -> Result<Vec<TaskId>, ProtocolError> {
        let Some(i) = self.slot(id) else {
            return self
                .refuse(ProtocolError::UnknownAgent {
                    what: "rejoin",
                    agent: id,
                })
                .map(|_| Vec::new());
        };
        if self.bodies[i].alive {
            return self
                .refuse(ProtocolError::NotLost { agent: id })
                .map(|_| Vec::new());
        }
        let recovered: Vec<AssignedTask> = self
            .tasks
            .iter()
            .filter(|t| t.state == TaskState::Assigned { agent: id })
            .map(|t| AssignedTask {
                task: t.id,
                tile: t.tile,
                share: t.share_gatherer,
                agreed_odometer: t.assigned_odometer,
            })
            .collect();
        let b = &mut self.bodies[i];
        b.alive = true;
        b.rejoined_at = Some(self.tick);
        b.stepped = None;
        b.suspended_since = None;
        b.gathered_last_tick.clear();
        b.recovered = recovered;
        self.mission.agents_rejoined += 1;
        self.mission.tasks_recovered += b.recovered.len() as u32;
        Ok(b.recovered.iter().map(|r| r.task).collect())
    }

    /// Check the task-state invariant at the end of every tick and count the ticks it fails
    /// (`tasks.invariant_breaks` in the report). Off by default: it costs about 15% of an
    /// in-process mission, which experiments do not pay; `hgmp run` (both transports) and the
    /// world process turn it on.
    pub fn check_every_tick(&mut self, on: bool) {
        self.checking = on;
    }

    /// Whether the runtime reported `id` lost and it has not rejoined.
    pub fn is_lost(&self, id: AgentId) -> bool {
        self.slot(id).is_some_and(|i| !self.bodies[i].alive)
    }

    /// Lost gatherers whose recovery window ends this tick: their tasks go back to `hidden`.
    pub(super) fn expire_windows(&mut self) {
        let (tick, window) = (self.tick, self.params.recovery_window);
        let expired: Vec<AgentId> = self
            .bodies
            .iter_mut()
            .filter(|b| b.suspended_since.is_some_and(|t| tick >= t + window))
            .map(|b| {
                b.suspended_since = None;
                b.id
            })
            .collect();
        for id in expired {
            self.return_tasks(id);
        }
    }
}
