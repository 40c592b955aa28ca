//! What the world's host's bridge tells the world of agents on other hosts. The bridge is a
//! thread of the world's process; the two share one [`Away`], made by whoever starts both and
//! handed to each.
//!
//! A slot is *gone* when the Zenoh liveliness token its host's bridge holds for it went (its
//! process died, or its host is cut off): the world loses it as it loses a local agent whose
//! process exited. A level, not an event: a slot is gone from the token's end until a token of
//! it comes again (its agent, restarted, rejoins), so a late look never loses the agent that
//! came back. The bridge also says how many messages from the network it refused (forged, of
//! another mission, malformed), which the world counts in the report's `invalid_messages` with
//! the ones it refuses itself; the count outlives the bridge (the world may write its report
//! after the bridge ended).

use std::sync::{Arc, Mutex, MutexGuard};

#[derive(Debug, Default)]
struct State {
    /// The slots gone now, in the order they went.
    gone: Vec<usize>,
    /// Messages from the network refused so far.
    refused: u32,
}

/// The bridge's word to the world of one mission; clones share it.
#[derive(Clone, Debug, Default)]
pub struct Away(Arc<Mutex<State>>);

impl Away {
    fn state(&self) -> MutexGuard<'_, State> {
        // A panicked holder left a plain list and a count: still good to read.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Say whether `slot` is gone.
    pub fn set(&self, slot: usize, gone: bool) {
        let mut s = self.state();
        s.gone.retain(|&g| g != slot);
        if gone {
            s.gone.push(slot);
        }
    }

    /// The slots gone now.
    pub fn gone(&self) -> Vec<usize> {
        self.state().gone.clone()
    }

    /// Forget every slot (the bridge ended: nobody speaks for the other hosts any more).
    pub fn clear(&self) {
        self.state().gone.clear();
    }

    /// The bridge has refused `n` messages from the network so far.
    pub fn set_refused(&self, n: u32) {
        self.state().refused = n;
    }

    /// Messages from the network the bridge refused.
    pub fn refused(&self) -> u32 {
        self.state().refused
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_is_gone_until_it_comes_back_and_handles_are_apart() {
        let a = Away::default();
        let seen = a.clone();
        let other = Away::default();
        a.set(2, true);
        a.set(2, true);
        other.set(1, true);
        assert_eq!(seen.gone(), vec![2]);
        a.set(2, false);
        assert!(seen.gone().is_empty());
        assert_eq!(other.gone(), vec![1]);
        other.clear();
        assert!(other.gone().is_empty());
    }

    #[test]
    fn refusals_are_a_running_total_that_outlives_the_clear() {
        let a = Away::default();
        assert_eq!(a.refused(), 0);
        a.set_refused(3);
        a.set_refused(5);
        a.clear();
        assert_eq!(a.clone().refused(), 5);
        assert_eq!(Away::default().refused(), 0);
    }
}
