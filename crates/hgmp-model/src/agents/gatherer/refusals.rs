//! The announcements a gatherer found it cannot take (ChoosePartner's steps 1-3 said no),
//! remembered while nothing the answer depends on changes. The answer is a function of the
//! gatherer's tile, odometer, distance since its last gather and plan (tiles, shares, agreed
//! odometers) and of the task's tile: distances are the grid's, whatever the cache holds, and
//! the reasoner never changes. A gatherer that stays where it is (an empty plan, or waiting)
//! would ask the same question of the same board tick after tick; it asks once.

use super::PlanEntry;
use crate::ground::grid::Tile;
use crate::ground::ids::TaskId;

/// The refused tasks and the state they were refused in.
#[derive(Clone, Debug, Default)]
pub(super) struct Refusals {
    /// The gatherer's tile, odometer and distance since its last gather (bits), and plan.
    state: Option<(Tile, u64, u64)>,
    plan: Vec<PlanEntry>,
    /// Sorted: every announcement on the board is looked up here each tick (hundreds of
    /// both with 500 agents; a scan of the list for each was a fifth of a gatherer's time).
    refused: Vec<(TaskId, Tile)>,
}

impl Refusals {
    /// Forget the refusals unless the gatherer is as it was when they were made.
    pub fn keep_if_same(
        &mut self,
        tile: Tile,
        odometer: f64,
        since_gather: f64,
        plan: &[PlanEntry],
    ) {
        let state = Some((tile, odometer.to_bits(), since_gather.to_bits()));
        if self.state != state || !same_plan(&self.plan, plan) {
            self.state = state;
            self.plan.clear();
            self.plan.extend_from_slice(plan);
            self.refused.clear();
        }
    }

    pub fn contains(&self, task: TaskId, tile: Tile) -> bool {
        self.refused.binary_search(&(task, tile)).is_ok()
    }

    pub fn add(&mut self, task: TaskId, tile: Tile) {
        if let Err(at) = self.refused.binary_search(&(task, tile)) {
            self.refused.insert(at, (task, tile));
        }
    }
}

/// The same entries, bit for bit.
fn same_plan(a: &[PlanEntry], b: &[PlanEntry]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.task == y.task
                && x.tile == y.tile
                && x.share.to_bits() == y.share.to_bits()
                && x.agreed_odometer.to_bits() == y.agreed_odometer.to_bits()
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_last_while_the_gatherer_is_unchanged() {
        let entry = PlanEntry {
            task: 3,
            tile: 40,
            share: 0.5,
            agreed_odometer: 7.0,
        };
        let mut r = Refusals::default();
        r.keep_if_same(5, 10.0, 2.0, &[entry]);
        r.add(9, 77);
        r.keep_if_same(5, 10.0, 2.0, &[entry]);
        assert!(r.contains(9, 77));
        assert!(!r.contains(9, 78) && !r.contains(8, 77));
        // Any change of what the answer depends on forgets them.
        let moved = PlanEntry {
            agreed_odometer: 7.5,
            ..entry
        };
        for (tile, odometer, since, plan) in [
            (6, 10.0, 2.0, vec![entry]),
            (5, 10.5, 2.0, vec![entry]),
            (5, 10.0, 2.5, vec![entry]),
            (5, 10.0, 2.0, vec![moved]),
            (5, 10.0, 2.0, vec![]),
        ] {
            let mut r = r.clone();
            r.keep_if_same(tile, odometer, since, &plan);
            assert!(!r.contains(9, 77));
        }
    }
}
