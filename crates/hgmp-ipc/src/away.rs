//! Agents of other hosts that a bridge in this process knows are gone: the Zenoh liveliness
//! token their host's bridge holds for them went (their process died, or their host is cut
//! off). The world (same process: the bridge is one of its threads) loses them as it loses a
//! local agent whose process exited. A level, not an event: a slot is gone from the token's
//! end until a token of it comes again (its agent, restarted, rejoins), so a late look never
//! loses the agent that came back.

use std::sync::Mutex;

/// (mission id, slot) of the slots gone.
static GONE: Mutex<Vec<(u64, usize)>> = Mutex::new(Vec::new());

/// Say whether `slot` of `mission` is gone.
pub fn set(mission: u64, slot: usize, gone: bool) {
    let Ok(mut g) = GONE.lock() else { return };
    g.retain(|&e| e != (mission, slot));
    if gone {
        g.push((mission, slot));
    }
}

/// The slots of `mission` gone now.
pub fn gone(mission: u64) -> Vec<usize> {
    match GONE.lock() {
        Ok(g) => g.iter().filter(|e| e.0 == mission).map(|e| e.1).collect(),
        Err(_) => Vec::new(),
    }
}

/// Forget every slot of `mission` (its bridge ended).
pub fn clear(mission: u64) {
    if let Ok(mut g) = GONE.lock() {
        g.retain(|e| e.0 != mission);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_is_gone_until_it_comes_back_and_missions_are_apart() {
        set(7, 2, true);
        set(7, 2, true);
        set(8, 1, true);
        assert_eq!(gone(7), vec![2]);
        set(7, 2, false);
        assert!(gone(7).is_empty());
        assert_eq!(gone(8), vec![1]);
        clear(8);
        assert!(gone(8).is_empty());
    }
}
