//! The recording's mirror of the model's keys: which keys a recording holds, in which order and
//! since which format version, and their values to and from `Params`. `hgmp-record` turns these
//! values into bytes (docs/recording.md); what a key is and where it goes is the table's.

use hgmp_model::params::{Obstacles, Params};

use crate::entry::Recorder;
use crate::table::KEYS;

/// The oldest recording format that holds the keys; a key added later says its own version.
pub const FIRST_FORMAT: u32 = 2;

/// A key's place in the recording's parameters: its position, and the first format version
/// that holds it (older recordings lack it, and it takes its default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    pub index: u16,
    pub since: u32,
}

/// How a recorded value is written (exhaustive: a new encoding must be written by the recording).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// A choice, by a byte.
    Byte,
    Uint,
    Uint64,
    Real,
    Flag,
    /// A number or none.
    MaybeReal,
    /// The grid's blocked tiles (random density or a map's tiles).
    Obstacles,
    /// A name (an allocator's).
    Text,
}

/// A recorded value.
#[derive(Clone, Debug, PartialEq)]
pub enum Recorded {
    Byte(u8),
    Uint(u32),
    Uint64(u64),
    Real(f64),
    Flag(bool),
    MaybeReal(Option<f64>),
    Obstacles(Obstacles),
    Text(String),
}

/// A key a recording holds.
#[derive(Clone, Copy)]
pub struct RecordedKey {
    name: &'static str,
    key: &'static dyn Recorder,
    slot: Slot,
}

impl RecordedKey {
    /// The dotted key, as in config files.
    pub fn name(&self) -> &'static str {
        self.name
    }

    pub fn slot(&self) -> Slot {
        self.slot
    }

    pub fn encoding(&self) -> Encoding {
        self.key.encoding()
    }

    /// What the bytes say, for docs/recording.md: `u8: 0 "nearest", 1 "coordinated"`.
    pub fn describe(&self) -> String {
        self.key.describe()
    }

    /// The key's value in `params`; an error for a value the table has no word for (an enum
    /// variant the key does not list), which no config can give.
    pub fn get(&self, params: &Params) -> Result<Recorded, String> {
        self.key.get(params)
    }

    /// Set the key's value in `params`; a value the key cannot take (a choice beyond its
    /// words, the wrong encoding) is refused with the key and what is allowed.
    pub fn set(&self, params: &mut Params, value: Recorded) -> Result<(), String> {
        self.key.set(params, value)
    }
}

/// The keys a recording of format `version` holds, in their order.
pub fn recorded_keys(version: u32) -> Vec<RecordedKey> {
    let mut out: Vec<RecordedKey> = KEYS
        .iter()
        .filter_map(|e| {
            let key = e.model()?;
            let slot = key.slot()?;
            Some(RecordedKey {
                name: e.name(),
                key,
                slot,
            })
        })
        .filter(|k| k.slot.since <= version)
        .collect();
    out.sort_by_key(|k| k.slot.index);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_in_order_and_new_keys_come_last() {
        let keys = recorded_keys(u32::MAX);
        for (i, k) in keys.iter().enumerate() {
            assert_eq!(
                usize::from(k.slot.index),
                i,
                "{}: slots 0, 1, 2, ...",
                k.name()
            );
            assert!(k.slot.since >= FIRST_FORMAT, "{}", k.name());
        }
        assert!(
            keys.windows(2).all(|w| w[0].slot.since <= w[1].slot.since),
            "a key added in a later format is recorded after the older ones"
        );
        // Only the model's keys: the runtime's are not part of `Params`.
        assert!(keys.iter().all(|k| !k.name().starts_with("runtime.")));
    }

    #[test]
    fn every_recorded_value_reads_back() {
        let mut p = Params::paper();
        p.comms.range = Some(12.5);
        p.obstacles = Obstacles::Random { density: 0.25 };
        p.hunter_frontier = hgmp_model::params::Frontier::Coordinated;
        let mut back = Params::paper();
        for k in recorded_keys(FIRST_FORMAT) {
            k.set(&mut back, k.get(&p).unwrap()).unwrap();
        }
        assert_eq!(back, p);
        let scheme = &recorded_keys(FIRST_FORMAT)[0];
        assert_eq!(scheme.name(), "scheme");
        assert_eq!(
            scheme.set(&mut back, Recorded::Byte(2)).unwrap_err(),
            "scheme = 2, allowed 0..=1"
        );
        assert!(scheme.set(&mut back, Recorded::Real(0.0)).is_err());
    }
}
