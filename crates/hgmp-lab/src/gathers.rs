//! How long the gathered tasks of a mission took: ticks from detection (the first tick a task is
//! no longer hidden: a hunter found it, or the central planner assigned it) and from its spawn
//! to its gathering. The report does not hold these, so the lab watches the world's tasks after
//! every tick of an in-process mission; the mission itself is the same (the watcher only reads).

use hgmp_model::world::{TaskState, World};
use serde::{Deserialize, Serialize};

use crate::stats;

/// The gathered tasks' times of one mission; NaN where it gathered none.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GatherTimes {
    /// Tasks gathered (as `mission.gathered`).
    pub tasks: u32,
    /// Mean and median ticks from detection to gathering.
    pub detect_mean: f64,
    pub detect_median: f64,
    /// Mean ticks from spawn to gathering.
    pub spawn_mean: f64,
}

/// Watches the world's tasks tick by tick.
#[derive(Debug, Default)]
pub struct Watcher {
    /// By task id: the tick it was first seen not hidden, and whether it is gathered.
    found: Vec<Option<u32>>,
    done: Vec<bool>,
    detect: Vec<f64>,
    spawn: Vec<f64>,
}

impl Watcher {
    /// Look at the world after a tick (`world.tick()` is then the next one).
    pub fn after_tick(&mut self, world: &World) {
        let ended = world.tick().saturating_sub(1);
        let tasks = world.tasks();
        if self.found.len() < tasks.len() {
            self.found.resize(tasks.len(), None);
            self.done.resize(tasks.len(), false);
        }
        for (i, t) in tasks.iter().enumerate() {
            match t.state {
                TaskState::Hidden => {}
                TaskState::Held { .. } | TaskState::Assigned { .. } => {
                    self.found[i].get_or_insert(ended);
                }
                TaskState::Gathered if !self.done[i] => {
                    self.done[i] = true;
                    let found = *self.found[i].get_or_insert(ended);
                    self.detect.push(f64::from(ended - found.min(ended)));
                    let spawned = t.spawned_tick.min(ended);
                    self.spawn.push(f64::from(ended - spawned));
                }
                TaskState::Gathered => {}
            }
        }
    }

    /// The times of the tasks gathered so far.
    pub fn times(&self) -> GatherTimes {
        let d = stats::describe(&self.detect);
        let s = stats::describe(&self.spawn);
        GatherTimes {
            tasks: self.detect.len() as u32,
            detect_mean: d.mean,
            detect_median: d.median,
            spawn_mean: s.mean,
        }
    }
}
