//! Seed ranges (`--missions N`, `--seeds A..B`) and `--shard I/N` slicing: shard I of N runs
//! the I-th of N contiguous, near-equal blocks of the seeds, so the shards together are the range.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::LabError;

/// The seeds `start..end` (half-open), written `A..B` in files and on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct SeedRange {
    pub start: u64,
    pub end: u64,
}

impl SeedRange {
    /// Seeds `0..n`; at least one.
    pub fn first(n: u64) -> Result<Self, LabError> {
        if n == 0 {
            return Err(LabError::BadSeeds {
                text: "0".into(),
                reason: "at least one mission is needed".into(),
            });
        }
        Ok(SeedRange { start: 0, end: n })
    }

    /// How many seeds.
    pub fn len(&self) -> u64 {
        self.end - self.start
    }

    /// Whether there is no seed (only a parsed range can never be empty).
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }

    /// The seeds, in order.
    pub fn iter(&self) -> impl Iterator<Item = u64> + use<> {
        self.start..self.end
    }

    /// Whether `seed` is in the range.
    pub fn contains(&self, seed: u64) -> bool {
        (self.start..self.end).contains(&seed)
    }

    /// The block of seeds of `shard`: block I of N contiguous blocks whose sizes differ by at
    /// most one. More shards than seeds is an error (a shard would run nothing).
    pub fn shard(&self, shard: Shard) -> Result<SeedRange, LabError> {
        let len = self.len() as u128;
        if shard.count as u128 > len {
            return Err(LabError::BadShard {
                text: shard.to_string(),
                reason: format!(
                    "{} shards of {} seeds ({self}) would leave some shards without a mission",
                    shard.count,
                    self.len()
                ),
            });
        }
        let at = |i: u32| self.start + (len * i as u128 / shard.count as u128) as u64;
        Ok(SeedRange {
            start: at(shard.index - 1),
            end: at(shard.index),
        })
    }
}

impl fmt::Display for SeedRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

impl From<SeedRange> for String {
    fn from(r: SeedRange) -> String {
        r.to_string()
    }
}

impl TryFrom<String> for SeedRange {
    type Error = LabError;
    fn try_from(s: String) -> Result<Self, LabError> {
        s.parse()
    }
}

impl FromStr for SeedRange {
    type Err = LabError;

    /// `A..B` (seeds A to B-1) or `A..=B` (seeds A to B).
    fn from_str(text: &str) -> Result<Self, LabError> {
        let bad = |reason: &str| LabError::BadSeeds {
            text: text.to_owned(),
            reason: reason.to_owned(),
        };
        let (a, b, inclusive) = if let Some((a, b)) = text.split_once("..=") {
            (a, b, true)
        } else if let Some((a, b)) = text.split_once("..") {
            (a, b, false)
        } else {
            return Err(bad("expected A..B (seeds A to B-1, e.g. 0..200) or A..=B"));
        };
        let number = |s: &str, which: &str| {
            s.trim().parse::<u64>().map_err(|_| {
                bad(&format!(
                    "the {which} `{}` is not a seed (0 or more)",
                    s.trim()
                ))
            })
        };
        let start = number(a, "start")?;
        let end = number(b, "end")?;
        let end = if inclusive {
            end.checked_add(1)
                .ok_or_else(|| bad("the end is too large"))?
        } else {
            end
        };
        if end <= start {
            return Err(bad(
                "the range is empty: A..B runs seeds A to B-1, so B must be above A",
            ));
        }
        Ok(SeedRange { start, end })
    }
}

/// Shard `index` of `count` (`--shard I/N`, I counted from 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = LabError;

    /// `I/N` with 1 <= I <= N.
    fn from_str(text: &str) -> Result<Self, LabError> {
        let bad = |reason: String| LabError::BadShard {
            text: text.to_owned(),
            reason,
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N, e.g. 2/4 (the second of four shards)".into()))?;
        let parse = |s: &str, what: &str| {
            s.trim()
                .parse::<u32>()
                .map_err(|_| bad(format!("the {what} `{}` is not a whole number", s.trim())))
        };
        let (index, count) = (parse(i, "shard index")?, parse(n, "shard count")?);
        if count == 0 {
            return Err(bad("the shard count must be at least 1".into()));
        }
        if index == 0 || index > count {
            return Err(bad(format!(
                "the index counts from 1 and must be at most the count (1..={count})"
            )));
        }
        Ok(Shard { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse() {
        assert_eq!(
            "3..7".parse::<SeedRange>().unwrap(),
            SeedRange { start: 3, end: 7 }
        );
        assert_eq!(
            "3..=7".parse::<SeedRange>().unwrap(),
            SeedRange { start: 3, end: 8 }
        );
        for bad in ["7..3", "3..3", "a..4", "4", "-1..3", "1..x"] {
            assert!(bad.parse::<SeedRange>().is_err(), "{bad}");
        }
    }

    #[test]
    fn shards_cover_the_range_once() {
        let r = SeedRange { start: 5, end: 15 };
        let mut seeds = Vec::new();
        for i in 1..=3 {
            seeds.extend(r.shard(Shard { index: i, count: 3 }).unwrap().iter());
        }
        assert_eq!(seeds, r.iter().collect::<Vec<_>>());
        assert!(
            r.shard(Shard {
                index: 1,
                count: 11
            })
            .is_err()
        );
    }

    #[test]
    fn shards_parse() {
        assert_eq!(
            "2/4".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 4 }
        );
        for bad in ["0/4", "5/4", "1/0", "1", "a/2", "1/b"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
