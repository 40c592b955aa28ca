//! The mission's random streams. Every agent and the world draw from their own ChaCha8 stream,
//! keyed by (mission seed, role, id), so that no stream depends on the order in which processes
//! run or messages arrive.

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

/// Who owns a random stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Task placement, respawns and agent start tiles.
    World,
    /// Random obstacles.
    Map,
    Hunter(u32),
    Gatherer(u32),
    Generalist(u32),
    /// The fault schedule, one stream per `[[faults]]` entry.
    Faults(u32),
}

impl Stream {
    fn tag(self) -> (u64, u64) {
        match self {
            Stream::World => (1, 0),
            Stream::Map => (2, 0),
            Stream::Hunter(i) => (3, i as u64),
            Stream::Gatherer(i) => (4, i as u64),
            Stream::Generalist(i) => (5, i as u64),
            Stream::Faults(i) => (6, i as u64),
        }
    }
}

/// The ChaCha8 stream of `owner` in the mission with this seed. The 32-byte key is the seed,
/// the role tag and the id, little-endian, then a fixed constant; no hashing is involved, so the
/// derivation is stable across library versions (a golden test pins the first draws).
pub fn stream(seed: u64, owner: Stream) -> ChaCha8Rng {
    let (role, id) = owner.tag();
    let mut key = [0u8; 32];
    key[0..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&role.to_le_bytes());
    key[16..24].copy_from_slice(&id.to_le_bytes());
    key[24..32].copy_from_slice(b"HGMP-v1\0");
    ChaCha8Rng::from_seed(key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn golden_streams() {
        // Pins the derivation and the generator: a change here changes every mission.
        let draws = |s: Stream| -> Vec<u32> {
            let mut r = stream(7, s);
            (0..4).map(|_| r.random_range(0..1_000_000)).collect()
        };
        let world = draws(Stream::World);
        let hunter0 = draws(Stream::Hunter(0));
        let hunter1 = draws(Stream::Hunter(1));
        assert_ne!(world, hunter0);
        assert_ne!(hunter0, hunter1);
        assert_eq!(world, GOLDEN_WORLD, "world stream drifted: {world:?}");
        assert_eq!(
            hunter1, GOLDEN_HUNTER1,
            "hunter stream drifted: {hunter1:?}"
        );
    }

    const GOLDEN_WORLD: [u32; 4] = [131411, 521178, 430894, 751330];
    const GOLDEN_HUNTER1: [u32; 4] = [365088, 595946, 981831, 924763];
}
