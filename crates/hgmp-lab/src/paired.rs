//! A paired comparison of one cell of a sweep with a reference cell on the same seeds: the mean
//! of the per-seed differences with its 95% t interval, a two-sided paired t-test and a verdict.
//! E8 compares each allocator with the paper's scheme this way, E7 each faulted cell with the
//! cell without faults.

use crate::experiments::ALPHA;
use crate::stats::{self, Alternative, Computed, Interval, TTest};

/// A cell's values of one metric, one per mission, with the missions' seeds (in the same order).
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    pub seeds: &'a [u64],
    pub values: &'a [f64],
}

/// `other` against `reference` on one metric.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Pairs (seeds) used, and left out for a value that is not finite.
    pub n: usize,
    pub non_finite: usize,
    pub mean_reference: f64,
    pub mean_other: f64,
    /// Mean of other - reference over the seeds, with its 95% t interval.
    pub mean_difference: f64,
    pub difference_ci: Computed<Interval>,
    /// Two-sided paired t-test at ALPHA, H0: no difference.
    pub t_test: Computed<TTest>,
    /// `better`, `worse` (than the reference, at ALPHA) or `no significant difference`.
    pub verdict: &'static str,
}

/// Compare `other` with `reference` pair by pair; cells that ran different seeds get no test.
pub fn compare(reference: Sample<'_>, other: Sample<'_>, higher_is_better: bool) -> Comparison {
    let same = reference.seeds == other.seeds;
    let (x, y, non_finite) = if same {
        stats::finite_pairs(other.values, reference.values)
    } else {
        (Vec::new(), Vec::new(), 0)
    };
    let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
    let t_test: Computed<TTest> = if same {
        stats::paired_t_test(&x, &y, 0.0, Alternative::TwoSided, ALPHA).into()
    } else {
        Computed::unavailable("the two cells ran different seeds, so they cannot be paired")
    };
    let verdict = match t_test.value() {
        Some(t) if t.reject_h0 && (t.mean_difference > 0.0) == higher_is_better => "better",
        Some(t) if t.reject_h0 => "worse",
        _ => "no significant difference",
    };
    let mean = |v: &[f64]| stats::describe(v).mean;
    Comparison {
        n: d.len(),
        non_finite,
        mean_reference: mean(&y),
        mean_other: mean(&x),
        mean_difference: mean(&d),
        difference_ci: stats::mean_ci(&d, 0.95).into(),
        t_test,
        verdict,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_consistent_loss_is_worse_and_identical_cells_have_no_test() {
        let seeds = [0, 1, 2, 3];
        let reference = [10.0, 20.0, 30.0, 40.0];
        let lower = [8.0, 17.5, 27.0, 36.0];
        let c = compare(
            Sample {
                seeds: &seeds,
                values: &reference,
            },
            Sample {
                seeds: &seeds,
                values: &lower,
            },
            true,
        );
        assert_eq!((c.n, c.verdict), (4, "worse"));
        assert!((c.mean_difference + 2.875).abs() < 1e-12, "{c:?}");
        assert!(c.difference_ci.value().unwrap().high < 0.0);
        // The same values: no variance of the differences, so no test and no verdict.
        let s = Sample {
            seeds: &seeds,
            values: &reference,
        };
        let c = compare(s, s, true);
        assert!(c.t_test.value().is_none());
        assert_eq!(
            (c.mean_difference, c.verdict),
            (0.0, "no significant difference")
        );
    }
}
