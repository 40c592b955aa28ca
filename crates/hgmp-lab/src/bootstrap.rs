//! A seeded bootstrap over missions, for the confidence intervals of statistics that have no
//! closed form (E6's half-eta latency and loss). The draws come from ChaCha8 with a fixed key, so
//! an interval is a pure function of the data; nothing here reads the clock or the OS's entropy.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

/// How an interval was computed, as the summaries record it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bootstrap {
    pub resamples: usize,
    /// The generator's seed (ChaCha8, key: the seed little-endian, then `HGMP-lab-boot`).
    pub seed: u64,
    /// The interval's coverage, e.g. 0.95: the (1 - level)/2 and (1 + level)/2 percentiles.
    pub level: f64,
}

impl Bootstrap {
    /// The lab's: 1000 resamples, 95% percentile intervals, seed 0.
    pub const DEFAULT: Bootstrap = Bootstrap {
        resamples: 1000,
        seed: 0,
        level: 0.95,
    };

    /// Each resample: `n` indices into 0..n drawn with replacement (none for n = 0).
    pub fn draws(&self, n: usize) -> Vec<Vec<usize>> {
        let mut key = [0u8; 32];
        key[0..8].copy_from_slice(&self.seed.to_le_bytes());
        key[8..21].copy_from_slice(b"HGMP-lab-boot");
        let mut rng = ChaCha8Rng::from_seed(key);
        (0..self.resamples)
            .map(|_| {
                if n == 0 {
                    Vec::new()
                } else {
                    (0..n).map(|_| rng.random_range(0..n)).collect()
                }
            })
            .collect()
    }

    /// The percentile interval of `values` (one per resample; +inf: beyond the range studied,
    /// e.g. eta_t never fell to half). A bound that falls on an infinite value is `None`.
    pub fn interval(&self, values: &[f64]) -> (Option<f64>, Option<f64>) {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
        v.sort_by(f64::total_cmp);
        let lo = percentile(&v, (1.0 - self.level) / 2.0);
        let hi = percentile(&v, (1.0 + self.level) / 2.0);
        (lo.filter(|x| x.is_finite()), hi.filter(|x| x.is_finite()))
    }
}

/// The q-quantile of sorted `v` (R type 7: linear between order statistics); an infinite
/// neighbour gives an infinite quantile.
pub fn percentile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() || !(0.0..=1.0).contains(&q) {
        return None;
    }
    let h = q * (v.len() - 1) as f64;
    let (i, frac) = (h.floor() as usize, h - h.floor());
    let a = v[i];
    if frac == 0.0 || i + 1 >= v.len() {
        return Some(a);
    }
    let b = v[i + 1];
    if !(a.is_finite() && b.is_finite()) {
        return Some(if a.is_infinite() { a } else { b });
    }
    Some(a + frac * (b - a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_seeded_and_in_range() {
        let b = Bootstrap {
            resamples: 5,
            ..Bootstrap::DEFAULT
        };
        let d = b.draws(7);
        assert_eq!(d, b.draws(7), "the same seed gives the same resamples");
        assert_eq!(d.len(), 5);
        assert!(d.iter().all(|r| r.len() == 7 && r.iter().all(|&i| i < 7)));
        let other = Bootstrap { seed: 1, ..b };
        assert_ne!(d, other.draws(7));
        // Pins the generator: a change of rand's sampling would move every interval.
        assert_eq!(d[0], GOLDEN, "the bootstrap's draws drifted: {:?}", d[0]);
        assert!(b.draws(0).iter().all(Vec::is_empty));
    }

    const GOLDEN: [usize; 7] = [1, 2, 1, 2, 3, 6, 0];

    #[test]
    fn percentiles_interpolate_and_keep_infinity() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&v, 0.5), Some(3.0));
        assert_eq!(percentile(&v, 0.125), Some(1.5));
        assert_eq!(percentile(&v, 1.0), Some(5.0));
        assert_eq!(percentile(&[], 0.5), None);
        let w = [1.0, 2.0, f64::INFINITY, f64::INFINITY];
        assert_eq!(percentile(&w, 0.9), Some(f64::INFINITY));
        let b = Bootstrap {
            level: 0.5,
            ..Bootstrap::DEFAULT
        };
        assert_eq!(b.interval(&w), (Some(1.75), None));
        assert_eq!(b.interval(&v), (Some(2.0), Some(4.0)));
    }
}
