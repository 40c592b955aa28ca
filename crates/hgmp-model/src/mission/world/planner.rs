//! The central planner (`allocator = "central"`): an omniscient reference that knows every
//! task from its spawn. At the start of every tick it assigns the idle gatherers (alive, nothing
//! assigned) to hidden tasks by an optimal assignment over path costs (the Hungarian method,
//! `pathfinding`'s `kuhn_munkres_min`), one task each; the gatherers hear of it in that tick's
//! observation. No exploration, no negotiation: its hunters take nothing and stay. A reference
//! for what exploration and negotiation cost the team, not an optimum (it never looks ahead).

use super::*;
use crate::agents::greedy::EVEN_SHARE;
use crate::maps::distance::Distances;
use pathfinding::prelude::{Matrix, kuhn_munkres_min};

/// Path costs in the assignment are integers: tiles times this (exact under 4-connectivity;
/// under 8-connectivity within a micro-tile, ties then by the method's own order).
const SCALE: f64 = 1e6;
/// An unreachable task's cost (the mission's grid has none; kept finite for the method).
const UNREACHABLE: i64 = i64::MAX / 1024;

/// The planner's distance fields, kept from tick to tick for the gatherers' tiles.
#[derive(Debug)]
pub(super) struct Planner {
    distances: Distances,
}

impl Planner {
    pub(super) fn new(grid: &Grid) -> Self {
        Planner {
            distances: Distances::new(grid),
        }
    }
}

/// The optimal assignment of rows to columns of `costs` (`rows x cols`, row-major): for each
/// row, its column, when `rows <= cols`; for each column, its row, otherwise (every row, or
/// every column, gets one). The Hungarian method; ties as `kuhn_munkres_min` breaks them.
pub fn assign(rows: usize, cols: usize, costs: &[i64]) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    if rows <= cols {
        let m = Matrix::from_vec(rows, cols, costs.to_vec()).expect("rows x cols costs");
        let (_, to) = kuhn_munkres_min(&m);
        to.into_iter().enumerate().collect()
    } else {
        let t: Vec<i64> = (0..cols)
            .flat_map(|c| (0..rows).map(move |r| costs[r * cols + c]))
            .collect();
        let m = Matrix::from_vec(cols, rows, t).expect("cols x rows costs");
        let (_, to) = kuhn_munkres_min(&m);
        let mut pairs: Vec<(usize, usize)> =
            to.into_iter().enumerate().map(|(c, r)| (r, c)).collect();
        pairs.sort_unstable();
        pairs
    }
}

impl World {
    /// Phase 1 (before the observations): assign the idle gatherers.
    pub(super) fn plan_central(&mut self) {
        let mut busy = vec![false; self.bodies.len()];
        let mut hidden = Vec::new();
        for t in &self.tasks {
            match t.state {
                TaskState::Assigned { agent } => {
                    if let Some(i) = self.slot(agent) {
                        busy[i] = true;
                    }
                }
                TaskState::Hidden => hidden.push(t.id),
                _ => {}
            }
        }
        let idle: Vec<usize> = (0..self.bodies.len())
            .filter(|&i| {
                let b = &self.bodies[i];
                b.id.role == Role::Gatherer && b.alive && !b.absent && !busy[i]
            })
            .collect();
        if idle.is_empty() || hidden.is_empty() {
            return;
        }
        let Some(planner) = self.planner.as_mut() else {
            return;
        };
        let tiles: Vec<Tile> = idle.iter().map(|&i| self.bodies[i].tile).collect();
        planner.distances.retain(|t| tiles.contains(&t));
        let mut costs = Vec::with_capacity(idle.len() * hidden.len());
        for &g in &tiles {
            for &task in &hidden {
                let from = self.tasks[task as usize].tile;
                // The field of the gatherer's tile, read at the task's.
                let d = planner.distances.between(&self.grid, from, g);
                costs.push(if d.is_finite() {
                    (d * SCALE).round() as i64
                } else {
                    UNREACHABLE
                });
            }
        }
        for (r, c) in assign(idle.len(), hidden.len(), &costs) {
            let (i, task) = (idle[r], hidden[c]);
            let id = self.bodies[i].id;
            let odometer = self.bodies[i].odometer;
            let t = &mut self.tasks[task as usize];
            t.state = TaskState::Assigned { agent: id };
            t.share_gatherer = EVEN_SHARE;
            t.assigned_odometer = odometer;
            let handed = AssignedTask {
                task,
                tile: t.tile,
                share: EVEN_SHARE,
                agreed_odometer: odometer,
            };
            self.bodies[i].assigned.push(handed);
            self.mission.agreements += 1;
            self.allocation.booked += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::assign;

    /// A 3 x 3 assignment computed by hand, with a unique optimum.
    #[test]
    fn a_three_by_three_assignment_computed_by_hand() {
        // rows: gatherers; columns: tasks.
        //        t0  t1  t2
        //   g0 [  4,  1,  3 ]
        //   g1 [  2,  0,  5 ]
        //   g2 [  3,  2,  2 ]
        // The six permutations cost: (0,1,2) 4+0+2=6, (0,2,1) 4+5+2=11, (1,0,2) 1+2+2=5,
        // (1,2,0) 1+5+3=9, (2,0,1) 3+2+2=7, (2,1,0) 3+0+3=6: the best is g0->t1, g1->t0, g2->t2.
        let costs = [4, 1, 3, 2, 0, 5, 3, 2, 2];
        assert_eq!(assign(3, 3, &costs), vec![(0, 1), (1, 0), (2, 2)]);
    }

    #[test]
    fn more_gatherers_than_tasks_and_the_reverse() {
        // Two gatherers, one task: the nearer takes it.
        assert_eq!(assign(2, 1, &[7, 3]), vec![(1, 0)]);
        // One gatherer, three tasks: the cheapest.
        assert_eq!(assign(1, 3, &[5, 2, 9]), vec![(0, 1)]);
        assert!(assign(0, 3, &[]).is_empty());
    }
}
