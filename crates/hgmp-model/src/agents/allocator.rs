//! The seam a gatherer-side allocator plugs into (`docs/allocators.md`): once a tick, in phase 3,
//! it is handed a [`Turn`] (plain data: its plan, the board, the messages of other gatherers that
//! reached it, the world's word on its claims, path distances) and answers a [`Decision`] (a claim
//! and messages to other gatherers). The gatherer's motion, planning and books stay the model's.
//!
//! Everything in and out is owned plain data and the trait has no generic method, so an
//! implementation can live behind a `Box<dyn GathererAllocator>` whose calls cross into another
//! language. What it says is checked like any agent's message: the world books a claim only for
//! an announced task, for a gatherer with room, once per task.

use crate::ground::grid::Tile;
use crate::ground::ids::TaskId;
use crate::ground::messages::{Announcement, Claim, PeerMessage, Settlement};

/// A task of the gatherer's plan, in path order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedTask {
    pub task: TaskId,
    pub tile: Tile,
}

/// What a gatherer-side allocator sees in one tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Turn {
    pub tick: u32,
    /// This gatherer's index, and how many gatherers the mission has.
    pub gatherer: u32,
    pub gatherers: u32,
    /// The grid's width: tile `t` is at `(t % width, t / width)`.
    pub width: u32,
    pub tile: Tile,
    /// Tasks it may still add: `gatherer.queue` minus its plan.
    pub room: u32,
    pub plan: Vec<PlannedTask>,
    /// The announced tasks it may consider, oldest first (first posted, then hunter).
    pub board: Vec<Announcement>,
    /// Other gatherers' messages that reached it now (SPEC section 12), by sending tick, then
    /// sender.
    pub messages: Vec<PeerMessage>,
    /// The world's word on its claims of the last tick (agreed: booked; else refused).
    pub settled: Vec<Settlement>,
    /// Path distances (tiles) between the points `[tile, plan tiles..., board tiles...]`,
    /// row-major: see [`Turn::distance`].
    pub distances: Vec<f64>,
}

/// What a gatherer-side allocator says in one tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Decision {
    /// At most one claim a tick: a task of the board, with the gatherer's share of I_ex.
    pub claim: Option<Claim>,
    /// Messages to other gatherers (`from` is filled in by the gatherer); at most
    /// [`crate::ground::limits::MAX_PEER_MESSAGES`] a tick.
    pub messages: Vec<PeerMessage>,
}

impl Turn {
    /// How many points `distances` is over.
    pub fn points(&self) -> usize {
        1 + self.plan.len() + self.board.len()
    }

    /// The path distance between points `i` and `j` (0: its tile, then the plan, then the board).
    pub fn distance(&self, i: usize, j: usize) -> f64 {
        let n = self.points();
        self.distances
            .get(i * n + j)
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// The point of the end of the plan (its own tile when the plan is empty).
    pub fn plan_end(&self) -> usize {
        self.plan.len()
    }

    /// The point of the `k`-th board task.
    pub fn board_point(&self, k: usize) -> usize {
        1 + self.plan.len() + k
    }

    /// The length of the open path through `path` (points, from the first).
    pub fn path_length(&self, path: &[usize]) -> f64 {
        path.windows(2).map(|w| self.distance(w[0], w[1])).sum()
    }

    /// The cheapest insertion of `point` into the open path `path` (which starts at point 0,
    /// the gatherer's tile, and stays first): the added length and the index it goes in at.
    pub fn insertion(&self, path: &[usize], point: usize) -> (f64, usize) {
        let mut best = (f64::INFINITY, path.len());
        for at in 1..=path.len() {
            let before = path[at - 1];
            let added = match path.get(at) {
                Some(&after) => {
                    self.distance(before, point) + self.distance(point, after)
                        - self.distance(before, after)
                }
                None => self.distance(before, point),
            };
            if added < best.0 {
                best = (added, at);
            }
        }
        best
    }
}

/// An allocator as one gatherer runs it. See the module doc.
pub trait GathererAllocator: Send {
    /// Phase 3 of every tick the gatherer takes part in.
    fn decide(&mut self, turn: &Turn) -> Decision;
}

/// What an allocator is built for: one gatherer of one mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    pub gatherer: u32,
    pub gatherers: u32,
    pub hunters: u32,
    /// `gatherer.queue`.
    pub queue: u32,
    pub seed: u64,
}
