//! A user's own allocator, run by HGMP without touching HGMP's crates: a gatherer that prices
//! every announced task by its own rule and claims the cheapest. This executable registers it as
//! `price-claims` and hands over to HGMP's command line, so it is also the executable the
//! launcher spawns for the world and every agent: the allocator runs in-process and as processes.
//!
//! ```sh
//! price-claims run --set 'allocator="price-claims"'                    # in-process
//! price-claims run --set 'allocator="price-claims"' --transport ipc    # one process per agent
//! ```

use hgmp_model::allocator::{Decision, GathererAllocator, Setup, Turn};
use hgmp_model::messages::Claim;
use std::process::ExitCode;

/// The detour (tiles) beyond which this gatherer will not take a task at any price.
const MAX_DETOUR: f64 = 60.0;

/// The allocator of one gatherer. It keeps nothing between ticks but what it learned of the
/// world's word on its claims.
struct PriceClaims {
    me: u32,
    /// Claims the world refused so far (it then asks a lower share next time).
    refused: u32,
}

impl PriceClaims {
    fn new(setup: &Setup) -> Self {
        PriceClaims {
            me: setup.gatherer,
            refused: 0,
        }
    }

    /// Its price of a task: the share of I_ex it asks for walking `detour` tiles to a task the
    /// hunter spent `hunt` tiles finding (the fair split of the work), less a little for each
    /// claim the world refused it (others wanted those tasks too).
    fn price(&self, detour: f64, hunt: f64) -> f64 {
        let fair = detour / (detour + hunt + 1.0);
        (fair - 0.02 * self.refused as f64).clamp(0.0, 1.0)
    }
}

impl GathererAllocator for PriceClaims {
    fn decide(&mut self, turn: &Turn) -> Decision {
        self.refused += turn.settled.iter().filter(|s| !s.agreed).count() as u32;
        let mut best: Option<(f64, usize, f64)> = None;
        if turn.room > 0 {
            // The path it walks now: its tile, then its plan.
            let path: Vec<usize> = (0..=turn.plan.len()).collect();
            for (k, a) in turn.board.iter().enumerate() {
                let (detour, _) = turn.insertion(&path, turn.board_point(k));
                // Gatherers of odd index prefer tasks found by hunters of odd index: any rule
                // of the user's own goes here.
                let affinity = if a.hunter % 2 == self.me % 2 {
                    0.9
                } else {
                    1.0
                };
                let score = detour * affinity;
                if detour <= MAX_DETOUR && best.is_none_or(|(s, _, _)| score < s) {
                    best = Some((score, k, detour));
                }
            }
        }
        let claim = best.map(|(_, k, detour)| {
            let a = turn.board[k];
            Claim {
                hunter: a.hunter,
                task: a.task,
                share_gatherer: self.price(detour, a.cost),
            }
        });
        Decision {
            claim,
            messages: Vec::new(),
        }
    }
}

fn main() -> ExitCode {
    let mut registry = hgmp::Registry::built_in();
    // Silent: it sends no messages to other gatherers.
    if let Err(e) = registry.register_silent("price-claims", |s| Box::new(PriceClaims::new(s))) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    hgmp::main_with(registry)
}
