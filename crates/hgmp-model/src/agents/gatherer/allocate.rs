//! The gatherer under the allocators other than the paper's scheme: a gatherer-side allocator's
//! turn and decision (`TaskRoute::Claims`: greedy, CBBA, a user's own), the sequential single-item
//! auction's choice and bid (`TaskRoute::Auction`), and the central planner's assignments
//! (`TaskRoute::Planner`). Its plan, path and steps stay those of `mod.rs`.

use super::{Candidate, Gatherer, Negotiation, PlanEntry};
use crate::agents::allocator::{GathererAllocator, PlannedTask, Turn};
use crate::agents::reasoning::ProfitInterval;
use crate::ground::comms::{Fate, Kind};
use crate::ground::grid::Tile;
use crate::ground::ids::AgentId;
use crate::ground::limits::{MAX_PEER_ENTRIES, MAX_PEER_MESSAGES};
use crate::ground::messages::{Announcement, AssignedTask, PeerMessage, Readiness};

/// A peer message on its way to this gatherer.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct HeldPeer {
    at: u32,
    sent: u32,
    order: u32,
    msg: PeerMessage,
}

/// A gatherer-side allocator, plugged into a gatherer (not cloned, not compared), the turn it
/// is handed (refilled every tick, so that its buffers are allocated once) and the points of
/// that turn's distances, and the peer messages due (a buffer).
#[derive(Default)]
pub(super) struct Plugged {
    allocator: Option<Box<dyn GathererAllocator>>,
    turn: Turn,
    points: Vec<Tile>,
    due: Vec<HeldPeer>,
}

impl std::fmt::Debug for Plugged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.allocator.is_some() {
            "Plugged(..)"
        } else {
            "Plugged(none)"
        })
    }
}

impl Gatherer {
    /// Plug in the gatherer-side allocator this gatherer decides by (`TaskRoute::Claims`).
    pub fn plug(&mut self, allocator: Box<dyn GathererAllocator>) {
        self.allocator.allocator = Some(allocator);
    }

    /// Fill this tick's turn for the board's `waiting` announcements (in trying order).
    fn fill_turn(&mut self, board: &[Announcement], waiting: &[usize]) {
        let mut turn = std::mem::take(&mut self.allocator.turn);
        let mut points = std::mem::take(&mut self.allocator.points);
        let last = points.len();
        let same = last > 0
            && last == 1 + self.plan.len() + waiting.len()
            && self
                .plan
                .iter()
                .map(|e| e.tile)
                .eq(points[1..=self.plan.len()].iter().copied())
            && waiting
                .iter()
                .map(|&i| board[i].tile)
                .eq(points[1 + self.plan.len()..].iter().copied());
        if !same {
            points.clear();
            points.push(self.tile);
            points.extend(self.plan.iter().map(|e| e.tile));
            points.extend(waiting.iter().map(|&i| board[i].tile));
        }
        points[0] = self.tile;
        self.fill_distances(&mut turn.distances, &points, same);
        self.allocator.points = points;
        turn.tick = self.tick;
        turn.gatherer = self.id;
        turn.gatherers = self.gatherers;
        turn.width = self.grid.width();
        turn.tile = self.tile;
        turn.room = (self.queue.saturating_sub(self.plan.len())) as u32;
        turn.plan.clear();
        turn.plan.extend(self.plan.iter().map(|e| PlannedTask {
            task: e.task,
            tile: e.tile,
        }));
        turn.board.clear();
        turn.board.extend(waiting.iter().map(|&i| board[i]));
        self.take_due_peers(&mut turn.messages);
        // The settlements change places with last tick's (cleared when the next come in).
        std::mem::swap(&mut turn.settled, &mut self.claims_settled);
        self.claims_settled.clear();
        self.allocator.turn = turn;
    }

    /// The path distances between `points`, row-major. With `same`, `distances` holds those of
    /// last tick's points, which differed only in the first (the gatherer's tile): only its row
    /// and column are computed again (a distance depends on its two tiles alone, see
    /// `Distances`).
    fn fill_distances(&mut self, distances: &mut Vec<f64>, points: &[Tile], same: bool) {
        let grid = &*self.grid;
        let n = points.len();
        let first = if same && distances.len() == n * n {
            0..1
        } else {
            distances.clear();
            distances.resize(n * n, 0.0);
            0..n
        };
        // Each distance reads the field of a plan or board tile (kept cached), never of the
        // gatherer's own tile.
        for j in 1..n {
            for i in first.clone() {
                distances[i * n + j] = self.distances.between(grid, points[i], points[j]);
            }
            distances[j * n] = distances[j];
        }
    }

    /// Phase 3 under `TaskRoute::Claims`: the allocator's decision. Its claim goes to the world in
    /// the step; a claim of a task on this board joins the plan at once (the world's refusal,
    /// in the next observation, takes it out again). Its messages get their fates now.
    pub(super) fn decide_claims(&mut self, board: &[Announcement], waiting: &[usize]) {
        if self.allocator.allocator.is_none() {
            return;
        }
        self.fill_turn(board, waiting);
        let Plugged {
            allocator, turn, ..
        } = &mut self.allocator;
        let Some(a) = allocator.as_mut() else {
            return;
        };
        let decision = a.decide(turn);
        if let Some(c) = decision.claim {
            self.claim = Some(c);
            let on_board = turn
                .board
                .iter()
                .find(|a| a.task == c.task && a.hunter == c.hunter)
                .copied();
            let share_ok = c.share_gatherer.is_finite() && (0.0..=1.0).contains(&c.share_gatherer);
            if let Some(a) = on_board
                && share_ok
                && !self.plan.iter().any(|e| e.task == c.task)
            {
                let mut entries = std::mem::take(&mut self.plan);
                entries.push(PlanEntry {
                    task: a.task,
                    tile: a.tile,
                    share: c.share_gatherer,
                    agreed_odometer: self.odometer,
                });
                self.route(&entries);
                self.plan = self
                    .scratch
                    .route
                    .order
                    .iter()
                    .map(|&i| entries[i])
                    .collect();
            }
        }
        for mut m in decision.messages.into_iter().take(MAX_PEER_MESSAGES) {
            m.from = self.id;
            m.entries.truncate(MAX_PEER_ENTRIES);
            self.send_peer(m);
        }
    }

    /// Send one peer message: one copy to each receiver (every other gatherer, or the one it
    /// names), each with its fate drawn as on any negotiation message.
    fn send_peer(&mut self, m: PeerMessage) {
        let (me, only) = (self.id, m.to);
        let receives = move |g: &u32| *g != me && only.is_none_or(|t| t == *g);
        let last = (0..self.gatherers)
            .filter(receives)
            .count()
            .saturating_sub(1);
        let mut m = Some(m);
        for (n, g) in (0..self.gatherers).filter(receives).enumerate() {
            let delivered = if self.link.perfect() {
                self.link.count_sent(Kind::Peer);
                true
            } else {
                let fate = self.link.send(AgentId::gatherer(g), Kind::Peer, self.tile);
                matches!(fate, Fate::Deliver { .. })
            };
            // The last receiver takes the message itself: one copy fewer of its entries.
            let copy = match (n == last, &m) {
                (true, _) => m.take(),
                (false, Some(msg)) if delivered => Some(msg.clone()),
                _ => None,
            };
            if let (true, Some(mut copy)) = (delivered, copy) {
                copy.to = Some(g);
                self.peer_out.push(copy);
            }
        }
    }

    /// The peer messages sent this tick, one a receiver (its `to`), in sending order, taken out.
    pub fn take_peer_out(&mut self) -> Vec<PeerMessage> {
        std::mem::take(&mut self.peer_out)
    }

    /// A peer message sent to this gatherer in tick `sent` reached its process: held until it
    /// is due (read in phase 3 of tick `sent + 1 + latency_to_gatherer`).
    pub fn receive_peer(&mut self, sent: u32, msg: PeerMessage) {
        if msg.to != Some(self.id) || msg.from >= self.gatherers || msg.from == self.id {
            self.link.tally.kind(Kind::Peer).late += 1;
            return;
        }
        let at = sent
            .saturating_add(1)
            .saturating_add(self.link.comms().latency_to_gatherer);
        self.peer_in.push(HeldPeer {
            at,
            sent,
            order: self.peer_order,
            msg,
        });
        self.peer_order = self.peer_order.wrapping_add(1);
    }

    /// Peer messages on their way to this gatherer.
    pub fn peers_in_flight(&self) -> usize {
        self.peer_in.len()
    }

    /// The peer messages due now into `out`, by sending tick, sender and arrival.
    fn take_due_peers(&mut self, out: &mut Vec<PeerMessage>) {
        out.clear();
        let tick = self.tick;
        let due = &mut self.allocator.due;
        due.clear();
        due.extend(self.peer_in.extract_if(.., |h| h.at <= tick));
        due.sort_by_key(|h| (h.sent, h.msg.from, h.order));
        self.link.tally.kind(Kind::Peer).delivered += due.len() as u32;
        out.extend(due.drain(..).map(|h| h.msg));
    }

    /// Phase 3 under `TaskRoute::Auction`: readiness for the oldest waiting announcement not in
    /// the plan (one auction a tick: the sequential single-item auction), with the marginal
    /// path cost of inserting it as the bid to come.
    pub(super) fn choose_ssi(&mut self, board: &[Announcement], waiting: &[usize]) {
        if (!self.link.perfect() && self.still_talking()) || self.plan.len() >= self.queue {
            return;
        }
        let Some(a) = waiting
            .iter()
            .map(|&i| board[i])
            .find(|a| !self.plan.iter().any(|e| e.task == a.task))
        else {
            return;
        };
        let Some(candidate) = self.consider_ssi(&a) else {
            return;
        };
        self.readiness = Some(Readiness {
            gatherer: self.id,
            hunter: a.hunter,
            task: a.task,
        });
        self.negotiation = Negotiation::AwaitingHunter {
            c: candidate,
            since: self.tick,
        };
    }

    /// The plan with `a` and the marginal cost of adding it (none: unreachable).
    pub(super) fn consider_ssi(&mut self, a: &Announcement) -> Option<Candidate> {
        let plan = self.plan.clone();
        self.route(&plan);
        let before: f64 = self.scratch.route.legs.iter().sum();
        let mut all = plan;
        all.push(PlanEntry {
            task: a.task,
            tile: a.tile,
            share: 0.0,
            agreed_odometer: self.odometer,
        });
        self.route(&all);
        let after: f64 = self.scratch.route.legs.iter().sum();
        let marginal = after - before;
        if !marginal.is_finite() {
            return None;
        }
        Some(Candidate {
            hunter: a.hunter,
            task: a.task,
            tile: a.tile,
            tick: self.tick,
            interval: ProfitInterval { low: 0.0, up: 1.0 },
            plan: self.scratch.route.order.iter().map(|&i| all[i]).collect(),
            marginal: marginal.max(0.0),
        })
    }

    /// Phase 1 under `TaskRoute::Planner`: the tasks the central planner assigned to this gatherer
    /// join its plan, in the order of a new path.
    pub(super) fn take_assigned(&mut self, assigned: &[AssignedTask]) {
        for r in assigned {
            if !self.plan.iter().any(|e| e.task == r.task) {
                self.plan.push(PlanEntry {
                    task: r.task,
                    tile: r.tile,
                    share: r.share,
                    agreed_odometer: r.agreed_odometer,
                });
            }
        }
        let entries = std::mem::take(&mut self.plan);
        self.route(&entries);
        self.plan = self
            .scratch
            .route
            .order
            .iter()
            .map(|&i| entries[i])
            .collect();
    }
}
