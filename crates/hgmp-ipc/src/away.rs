//! Agents of other hosts that a bridge in this process knows are gone: the Zenoh liveliness
//! token their host's bridge holds for them went (their process died, or their host is cut
//! off). The world (same process: the bridge is one of its threads) loses them as it loses a
//! local agent whose process exited. A level, not an event: a slot is gone from the token's
//! end until a token of it comes again (its agent, restarted, rejoins), so a late look never
//! loses the agent that came back.
//!
//! The bridge also says here how many messages from the network it refused (forged, of another
//! mission, malformed), which the world counts in the report's `invalid_messages` as the ones
//! it refuses itself.

use std::sync::Mutex;

/// (mission id, slot) of the slots gone.
static GONE: Mutex<Vec<(u64, usize)>> = Mutex::new(Vec::new());

/// (mission id, messages refused so far) by the bridges of this process. Kept after the
/// bridge's end: the world may write its report after it.
static REFUSED: Mutex<Vec<(u64, u32)>> = Mutex::new(Vec::new());

/// The bridge of `mission` has refused `n` messages from the network so far.
pub fn set_refused(mission: u64, n: u32) {
    let Ok(mut r) = REFUSED.lock() else { return };
    match r.iter_mut().find(|e| e.0 == mission) {
        Some(e) => e.1 = n,
        None => r.push((mission, n)),
    }
}

/// Messages from the network the bridge of `mission` refused.
pub fn refused(mission: u64) -> u32 {
    match REFUSED.lock() {
        Ok(r) => r.iter().find(|e| e.0 == mission).map_or(0, |e| e.1),
        Err(_) => 0,
    }
}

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

    #[test]
    fn refusals_are_a_running_total_per_mission() {
        assert_eq!(refused(17), 0);
        set_refused(17, 3);
        set_refused(17, 5);
        set_refused(18, 1);
        clear(17);
        assert_eq!((refused(17), refused(18)), (5, 1));
    }
}
