//! The consensus-based bundle algorithm (`allocator = "cbba"`; Choi, Brunet and How, IEEE T-RO
//! 2009) as a [`GathererAllocator`]: each gatherer builds a bundle of announced tasks by
//! marginal path cost, and the gatherers agree on each task's winner by messages among
//! themselves, with the paper's conflict-resolution rules (its Table 1). One consensus round a
//! tick: the messages of tick t are read in tick t + 1 (+ the latency to gatherers). A gatherer
//! claims the first task of its bundle once it has been its winner for a whole round; the world
//! books the first claim of a task. Bundles hold at most the gatherer's room.

use crate::agents::allocator::{Decision, GathererAllocator, Setup, Turn};
use crate::agents::greedy::EVEN_SHARE;
use crate::ground::ids::TaskId;
use crate::ground::limits::MAX_PEER_ENTRIES;
use crate::ground::messages::{Claim, PeerEntry, PeerMessage};
use std::collections::BTreeMap;

/// The `task` of an entry that carries a timestamp (`agent`'s information is as of `tick`).
pub const STAMP: u32 = u32::MAX;
/// "No winner" in an entry's `agent`.
pub const NOBODY: u32 = u32::MAX;

/// A task's winning bid as one gatherer believes it: a score (minus the marginal path cost;
/// higher is better) and who placed it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Win {
    pub score: f64,
    pub winner: Option<u32>,
}

const NONE: Win = Win {
    score: 0.0,
    winner: None,
};

/// Whether bid `(a, by a_who)` beats bid `b`: a higher score, ties to the lower gatherer.
fn beats(a: f64, a_who: u32, b: Win) -> bool {
    match b.winner {
        None => true,
        Some(w) => a > b.score || (a == b.score && a_who < w),
    }
}

/// One gatherer's CBBA state.
#[derive(Clone, Debug)]
pub struct Cbba {
    me: u32,
    /// What it believes of every task it knows: y and z of the paper.
    wins: BTreeMap<TaskId, Win>,
    /// The tick of the latest information it has from each gatherer (s of the paper).
    stamps: Vec<Option<u32>>,
    /// Its bundle, in the order the tasks were added, with the tick each was added in.
    bundle: Vec<(TaskId, u32)>,
    /// Scratch: the timestamps of the message being heard, and the path of bundle building.
    their_stamps: Vec<Option<u32>>,
    path: Vec<usize>,
}

impl Cbba {
    pub fn new(setup: &Setup) -> Self {
        Cbba {
            me: setup.gatherer,
            wins: BTreeMap::new(),
            stamps: vec![None; setup.gatherers as usize],
            bundle: Vec::new(),
            their_stamps: Vec::new(),
            path: Vec::new(),
        }
    }

    /// What it believes of `task` (for tests).
    pub fn win(&self, task: TaskId) -> Option<Win> {
        self.wins.get(&task).copied()
    }

    /// Its bundle's tasks, in the order they were added.
    pub fn bundle(&self) -> Vec<TaskId> {
        self.bundle.iter().map(|b| b.0).collect()
    }

    fn stamp(&self, k: u32) -> Option<u32> {
        self.stamps.get(k as usize).copied().flatten()
    }

    /// Table 1 of the paper: what receiver `me` does with sender `k`'s belief about one task.
    fn resolve(&self, k: u32, theirs: Win, mine: Win, their_stamps: &[Option<u32>]) -> Option<Win> {
        let me = self.me;
        let newer = |m: u32| their_stamps.get(m as usize).copied().flatten() > self.stamp(m);
        let outbids = theirs.winner.is_some_and(|w| beats(theirs.score, w, mine));
        let update = Some(theirs);
        let reset = Some(NONE);
        match (theirs.winner, mine.winner) {
            (Some(z), Some(i)) if z == k && i == me => outbids.then_some(theirs),
            (Some(z), Some(i)) if z == k && i == k => update,
            (Some(z), Some(m)) if z == k => (newer(m) || outbids).then_some(theirs),
            (Some(z), None) if z == k => update,
            (Some(z), Some(i)) if z == me && i == me => None,
            (Some(z), Some(i)) if z == me && i == k => reset,
            (Some(z), Some(m)) if z == me => newer(m).then_some(NONE),
            (Some(z), None) if z == me => None,
            (Some(m), Some(i)) if i == me => (newer(m) && outbids).then_some(theirs),
            (Some(m), Some(i)) if i == k => {
                if newer(m) {
                    update
                } else {
                    reset
                }
            }
            (Some(m), Some(n)) if n == m => newer(m).then_some(theirs),
            (Some(m), Some(n)) => {
                if newer(m) && (newer(n) || outbids) {
                    update
                } else if newer(n)
                    && self.stamp(m) > their_stamps.get(m as usize).copied().flatten()
                {
                    reset
                } else {
                    None
                }
            }
            (Some(m), None) => newer(m).then_some(theirs),
            (None, Some(i)) if i == me => None,
            (None, Some(i)) if i == k => update,
            (None, Some(m)) => newer(m).then_some(theirs),
            (None, None) => None,
        }
    }

    /// Consensus: take in one message from gatherer `k`.
    fn hear(&mut self, k: u32, entries: &[PeerEntry]) {
        let mut stamps = std::mem::take(&mut self.their_stamps);
        stamps.clear();
        stamps.resize(self.stamps.len(), None);
        for e in entries.iter().filter(|e| e.task == STAMP) {
            if let Some(s) = stamps.get_mut(e.agent as usize) {
                *s = Some(e.tick);
            }
        }
        let gatherers = self.stamps.len() as u32;
        let belief = move |e: &PeerEntry| {
            let winner = (e.agent != NOBODY && e.agent < gatherers).then_some(e.agent);
            Win {
                score: e.value,
                winner,
            }
        };
        let beliefs = entries
            .iter()
            .filter(|e| e.task != STAMP && e.value.is_finite());
        // A CBBA sender lists each task once, in order: take them as they come. Anything else
        // (a buggy or hostile sender) is read as a map, the last word on a task winning.
        let sorted = beliefs
            .clone()
            .zip(beliefs.clone().skip(1))
            .all(|(a, b)| a.task < b.task);
        if sorted {
            for e in beliefs {
                self.settle(k, e.task, belief(e), &stamps);
            }
        } else {
            let theirs: BTreeMap<TaskId, Win> = beliefs.map(|e| (e.task, belief(e))).collect();
            for (&task, &w) in &theirs {
                self.settle(k, task, w, &stamps);
            }
        }
        for (m, s) in stamps.iter().enumerate() {
            if m as u32 != self.me && *s > self.stamps[m] {
                self.stamps[m] = *s;
            }
        }
        self.their_stamps = stamps;
    }

    /// Table 1 for one task of sender `k`'s message.
    fn settle(&mut self, k: u32, task: TaskId, theirs: Win, stamps: &[Option<u32>]) {
        let mine = self.wins.get(&task).copied().unwrap_or(NONE);
        if let Some(new) = self.resolve(k, theirs, mine, stamps) {
            self.wins.insert(task, new);
        }
    }

    /// Release the first task it was outbid for and every task added after it.
    fn release_outbid(&mut self) {
        let me = self.me;
        let Some(n) = self
            .bundle
            .iter()
            .position(|(t, _)| self.wins.get(t).and_then(|w| w.winner) != Some(me))
        else {
            return;
        };
        for (t, _) in self.bundle.drain(n..).skip(1) {
            if let Some(w) = self.wins.get_mut(&t)
                && w.winner == Some(me)
            {
                *w = NONE;
            }
        }
    }

    /// The path through the plan, the claimed task and the bundle (cheapest insertions), into
    /// `path`.
    fn path_into(&self, turn: &Turn, claimed: Option<usize>, path: &mut Vec<usize>) {
        path.clear();
        path.extend(0..=turn.plan.len());
        let points = claimed.into_iter().chain(
            self.bundle
                .iter()
                .filter_map(|(t, _)| turn.board.iter().position(|a| a.task == *t))
                .map(|k| turn.board_point(k)),
        );
        for p in points {
            let (_, at) = turn.insertion(path, p);
            path.insert(at, p);
        }
    }

    /// Bundle building: add the best task it can outbid for until the bundle fills its room.
    fn build(&mut self, turn: &Turn, room: usize, claimed: Option<usize>) {
        let mut path = std::mem::take(&mut self.path);
        while self.bundle.len() < room {
            self.path_into(turn, claimed, &mut path);
            let mut best: Option<(f64, TaskId)> = None;
            for (k, a) in turn.board.iter().enumerate() {
                let point = turn.board_point(k);
                if path.contains(&point) || turn.plan.iter().any(|p| p.task == a.task) {
                    continue;
                }
                let score = -turn.insertion(&path, point).0;
                let current = self.wins.get(&a.task).copied().unwrap_or(NONE);
                if score.is_finite()
                    && beats(score, self.me, current)
                    && best.is_none_or(|(s, t)| score > s || (score == s && a.task < t))
                {
                    best = Some((score, a.task));
                }
            }
            let Some((score, task)) = best else { break };
            self.bundle.push((task, turn.tick));
            self.wins.insert(
                task,
                Win {
                    score,
                    winner: Some(self.me),
                },
            );
        }
        self.path = path;
    }

    /// The message of this tick: every task's believed winner, then the timestamps.
    fn message(&self) -> PeerMessage {
        let tasks = self.wins.iter().map(|(&task, w)| PeerEntry {
            task,
            agent: w.winner.unwrap_or(NOBODY),
            tick: 0,
            value: if w.winner.is_some() { w.score } else { 0.0 },
        });
        let stamps = self
            .stamps
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.map(|s| (k, s)))
            .map(|(k, s)| PeerEntry {
                task: STAMP,
                agent: k as u32,
                tick: s,
                value: 0.0,
            });
        PeerMessage {
            from: self.me,
            to: None,
            entries: {
                let n = self.wins.len() + self.stamps.iter().flatten().count();
                let mut entries = Vec::with_capacity(n.min(MAX_PEER_ENTRIES));
                entries.extend(tasks.chain(stamps).take(MAX_PEER_ENTRIES));
                entries
            },
        }
    }
}

impl GathererAllocator for Cbba {
    fn decide(&mut self, turn: &Turn) -> Decision {
        if let Some(s) = self.stamps.get_mut(self.me as usize) {
            *s = Some(turn.tick);
        }
        for m in &turn.messages {
            if m.from != self.me {
                self.hear(m.from, &m.entries);
            }
        }
        // Tasks no longer announced were booked or dropped: forgotten.
        let on_board = |t: &TaskId| turn.board.iter().any(|a| a.task == *t);
        self.wins.retain(|t, _| on_board(t));
        self.bundle.retain(|(t, _)| on_board(t));
        self.release_outbid();
        let mut claim = None;
        let mut claimed = None;
        if turn.room > 0
            && let Some(&(task, added)) = self.bundle.first()
            && added < turn.tick
            && let Some(k) = turn.board.iter().position(|a| a.task == task)
        {
            self.bundle.remove(0);
            claimed = Some(turn.board_point(k));
            claim = Some(Claim {
                hunter: turn.board[k].hunter,
                task,
                share_gatherer: EVEN_SHARE,
            });
        }
        let room = (turn.room as usize).saturating_sub(claim.is_some() as usize);
        self.build(turn, room, claimed);
        Decision {
            claim,
            messages: vec![self.message()],
        }
    }
}
