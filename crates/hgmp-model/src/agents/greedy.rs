//! The greedy baseline (`allocator = "greedy"`): every gatherer with room claims the announced
//! task nearest to the end of its plan, by path distance (ties: lower task id). No prices, no
//! margins; the world is the notary (the first claim of a task in sender order is booked, a
//! second is refused). A [`GathererAllocator`] like a user's own.

use crate::agents::allocator::{Decision, GathererAllocator, Turn};
use crate::ground::messages::Claim;

/// The gatherer's share of I_ex under an allocator with no prices: an even split.
pub const EVEN_SHARE: f64 = 0.5;

/// See the module doc.
#[derive(Clone, Copy, Debug, Default)]
pub struct Greedy;

impl GathererAllocator for Greedy {
    fn decide(&mut self, turn: &Turn) -> Decision {
        let mut best: Option<(f64, u32, usize)> = None;
        if turn.room > 0 {
            for (k, a) in turn.board.iter().enumerate() {
                if turn.plan.iter().any(|p| p.task == a.task) {
                    continue;
                }
                let d = turn.distance(turn.plan_end(), turn.board_point(k));
                if d.is_finite()
                    && best.is_none_or(|(bd, bt, _)| d < bd || (d == bd && a.task < bt))
                {
                    best = Some((d, a.task, k));
                }
            }
        }
        Decision {
            claim: best.map(|(_, _, k)| Claim {
                hunter: turn.board[k].hunter,
                task: turn.board[k].task,
                share_gatherer: EVEN_SHARE,
            }),
            messages: Vec::new(),
        }
    }
}
