//! What the world's host's bridge tells the world of agents on other hosts. The bridge is a
//! process of its own (`hgmp-bridge`), so what it says is in the mission's shared memory: a
//! word in each agent's cell of the bells file and one in the world's (`bells.rs`). Both ends
//! make an [`Away`] of the same bells file for the slots named by `--remote`, and look at no
//! other slot: a word another process wrote for a local agent is never read.
//!
//! A slot is *gone* when the Zenoh liveliness token its host's bridge holds for it went (its
//! process died, or its host is cut off): the world loses it as it loses a local agent whose
//! process exited. A level, not an event: a slot is gone from the token's end until a token of
//! it comes again (its agent, restarted, rejoins), so a late look never loses the agent that
//! came back. The bridge also says how many messages from the network it refused (forged, of
//! another mission, malformed), which the world counts in the report's `invalid_messages` with
//! the ones it refuses itself; the count outlives the bridge (it stays in the file, which the
//! world holds until its report is written).

use crate::bells::{Bells, Door};
use std::sync::atomic::Ordering::SeqCst;

/// The bridge's word to the world of one mission, for the slots of agents on other hosts.
#[derive(Clone, Debug)]
pub struct Away {
    bells: Bells,
    /// The slots of the agents on other hosts, ascending.
    remote: Vec<usize>,
}

impl Away {
    /// The words of `bells` for the agents of `remote` slots (slots the file does not hold
    /// are left out).
    pub fn new(bells: &Bells, remote: &[usize]) -> Away {
        let mut remote: Vec<usize> = remote
            .iter()
            .copied()
            .filter(|&s| s < bells.agents())
            .collect();
        remote.sort_unstable();
        remote.dedup();
        Away {
            bells: bells.clone(),
            remote,
        }
    }

    fn word(&self, slot: usize) -> Option<&std::sync::atomic::AtomicU32> {
        if self.remote.binary_search(&slot).is_err() {
            return None;
        }
        self.bells.bridge_word(Door::Slot(slot as u32))
    }

    /// Say whether `slot` is gone (nothing for a slot not on another host).
    pub fn set(&self, slot: usize, gone: bool) {
        if let Some(w) = self.word(slot) {
            w.store(u32::from(gone), SeqCst);
        }
    }

    /// The slots gone now, ascending.
    pub fn gone(&self) -> Vec<usize> {
        self.remote
            .iter()
            .copied()
            .filter(|&s| self.word(s).is_some_and(|w| w.load(SeqCst) != 0))
            .collect()
    }

    /// Forget every slot (the bridge ended: nobody speaks for the other hosts any more).
    pub fn clear(&self) {
        for &s in &self.remote {
            self.set(s, false);
        }
    }

    /// The bridge has refused `n` messages from the network so far.
    pub fn set_refused(&self, n: u32) {
        if let Some(w) = self.bells.bridge_word(Door::World) {
            w.store(n, SeqCst);
        }
    }

    /// Messages from the network the bridge refused.
    pub fn refused(&self) -> u32 {
        self.bells
            .bridge_word(Door::World)
            .map_or(0, |w| w.load(SeqCst))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_env::env;
    use std::time::Instant;

    /// The child side of [`what_the_bridge_says_crosses_processes`]: run by it, in a process
    /// of its own, with the mission's runtime root in `HGMP_AWAY_ROOT`.
    #[test]
    #[ignore = "the bridge's side of what_the_bridge_says_crosses_processes"]
    fn away_child() {
        let root = std::env::var("HGMP_AWAY_ROOT").expect("run by its parent test");
        let name = std::env::var("HGMP_AWAY_NAME").expect("run by its parent test");
        let env = crate::MissionEnv::in_root(&name, std::path::Path::new(&root)).unwrap();
        let bells = Bells::open(&env, Instant::now()).unwrap();
        let away = Away::new(&bells, &[1, 3]);
        away.set(3, true);
        away.set(1, true);
        away.set(1, false);
        // Not a remote slot: not written.
        away.set(0, true);
        away.set_refused(7);
    }

    #[test]
    fn what_the_bridge_says_crosses_processes() {
        let env = env();
        let bells = Bells::create(&env, 4).unwrap();
        let world = Away::new(&bells, &[3, 1, 9]);
        assert!(world.gone().is_empty());
        assert_eq!(world.refused(), 0);
        let root = env.dir.parent().unwrap();
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "away::tests::away_child",
                "--ignored",
                "--nocapture",
            ])
            .env("HGMP_AWAY_ROOT", root)
            .env("HGMP_AWAY_NAME", &env.name)
            .output()
            .unwrap();
        assert!(out.status.success(), "the child: {out:?}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("1 passed"),
            "the child ran: {out:?}"
        );
        assert_eq!(world.gone(), vec![3]);
        assert_eq!(world.refused(), 7);
        // A word written for a local agent is not read as one of the remote agents'.
        assert_eq!(bells_word(&bells, 0), 0);
        world.clear();
        assert!(world.gone().is_empty());
        assert_eq!(world.refused(), 7, "the count outlives the clear");
    }

    fn bells_word(bells: &Bells, slot: u32) -> u32 {
        bells
            .bridge_word(Door::Slot(slot))
            .map_or(0, |w| w.load(SeqCst))
    }

    #[test]
    fn slots_not_on_another_host_are_neither_written_nor_read() {
        let env = env();
        let bells = Bells::create(&env, 3).unwrap();
        let a = Away::new(&bells, &[2, 2, 5]);
        let local = Away::new(&bells, &[0]);
        a.set(0, true);
        a.set(5, true);
        assert_eq!(bells_word(&bells, 0), 0);
        assert!(local.gone().is_empty());
        a.set(2, true);
        a.set(2, true);
        assert_eq!(Away::new(&bells, &[2]).gone(), vec![2]);
        a.set(2, false);
        assert!(a.gone().is_empty());
    }
}
