//! The statistics against values computed independently with SciPy.
//!
//! How the expected numbers were produced: SciPy 1.17.1 with NumPy 2.4.6 (`pip install scipy`,
//! Python 3.11.7), each number printed with Python's `repr` (the shortest text that
//! reads back to the same double):
//!   ANOVA:    r = scipy.stats.f_oneway(a, b, c, d); r.statistic, r.pvalue;
//!             F crit = scipy.stats.f.ppf(0.95, k - 1, n - k)
//!   two-sided paired t: r = scipy.stats.ttest_rel(x, y); r.statistic, r.pvalue, r.df;
//!             t crit = scipy.stats.t.ppf(0.975, 9)
//!   one-sided with D0: d0 = 0.7 * lo.mean();
//!             r = scipy.stats.ttest_1samp(hi - lo, popmean=d0, alternative="greater");
//!             t crit = scipy.stats.t.ppf(0.95, 9)
//!   one-sided, D0 = 0: scipy.stats.ttest_rel(hi, lo, alternative="greater")
//! with the data vectors written out below.

use hgmp_lab::stats::{Alternative, StatsError, one_way_anova, paired_t_test};

fn close(got: f64, want: f64, rel: f64) {
    let err = ((got - want) / want).abs();
    assert!(err < rel, "got {got}, want {want} (relative error {err:e})");
}

#[test]
fn anova_matches_scipy() {
    let groups = vec![
        vec![0.21, 0.25, 0.19, 0.30, 0.27, 0.22],
        vec![0.24, 0.28, 0.26, 0.31, 0.20],
        vec![0.18, 0.23, 0.21, 0.19, 0.25, 0.22, 0.20],
        vec![0.29, 0.33, 0.27, 0.35, 0.30, 0.28],
    ];
    let a = one_way_anova(&groups, 0.05).unwrap();
    assert_eq!(
        (a.groups, a.n, a.df_between, a.df_within),
        (4, 24, 3.0, 20.0)
    );
    close(a.f, 8.046695576990627, 1e-12);
    close(a.p, 0.0010344146952532508, 1e-9);
    close(a.f_crit, 3.098391212140781, 1e-9);
    assert!(a.reject_h0);

    let groups = vec![
        vec![1.0, 1.2, 0.9, 1.1],
        vec![1.05, 1.15, 0.95, 1.0, 1.1],
        vec![1.3, 1.1, 1.2],
    ];
    let a = one_way_anova(&groups, 0.05).unwrap();
    close(a.f, 2.3980263157894757, 1e-12);
    close(a.p, 0.14628321650781054, 1e-9);
    close(a.f_crit, 4.256494729093747, 1e-9);
    assert!(!a.reject_h0);
}

const X: [f64; 10] = [
    0.052, 0.047, 0.061, 0.055, 0.049, 0.058, 0.050, 0.063, 0.054, 0.048,
];
const Y: [f64; 10] = [
    0.050, 0.049, 0.057, 0.056, 0.045, 0.055, 0.051, 0.058, 0.050, 0.047,
];
const HI: [f64; 10] = [
    0.090, 0.102, 0.085, 0.110, 0.095, 0.099, 0.088, 0.105, 0.093, 0.101,
];
const LO: [f64; 10] = [
    0.050, 0.055, 0.049, 0.060, 0.052, 0.058, 0.047, 0.061, 0.053, 0.054,
];

#[test]
fn two_sided_paired_t_test_matches_scipy() {
    let t = paired_t_test(&X, &Y, 0.0, Alternative::TwoSided, 0.05).unwrap();
    assert_eq!((t.n, t.dof), (10, 9.0));
    close(t.t, 2.389564306456816, 1e-10);
    close(t.p, 0.040586367072541166, 1e-9);
    close(t.t_crit, 2.262157162798205, 1e-9);
    assert!(t.reject_h0);
    // Swapping the samples flips t, not p.
    let u = paired_t_test(&Y, &X, 0.0, Alternative::TwoSided, 0.05).unwrap();
    close(-u.t, t.t, 1e-12);
    close(u.p, t.p, 1e-12);
}

#[test]
fn one_sided_paired_t_test_with_d0_matches_scipy() {
    // D0 = 0.7 * LO.mean(), as SciPy printed it.
    let t = paired_t_test(&HI, &LO, 0.03773, Alternative::Greater, 0.05).unwrap();
    close(t.t, 3.9156180878068527, 1e-10);
    close(t.p, 0.001767215575005633, 1e-9);
    close(t.t_crit, 1.833112932656237, 1e-9);
    assert!(t.reject_h0);
    let t = paired_t_test(&HI, &LO, 0.0, Alternative::Greater, 0.05).unwrap();
    close(t.t, 32.49129902648243, 1e-10);
    close(t.p, 6.09331956620145e-11, 1e-6);
}

#[test]
fn degenerate_data_are_refused() {
    assert!(matches!(
        one_way_anova(&[vec![1.0, 2.0]], 0.05),
        Err(StatsError::TooFew { .. })
    ));
    assert_eq!(
        one_way_anova(&[vec![1.0, 1.0], vec![2.0, 2.0]], 0.05),
        Err(StatsError::ZeroVariance)
    );
    assert_eq!(
        paired_t_test(&[1.0, 2.0], &[1.0], 0.0, Alternative::TwoSided, 0.05),
        Err(StatsError::LengthMismatch(2, 1))
    );
    assert_eq!(
        paired_t_test(
            &[1.0, f64::INFINITY],
            &[1.0, 2.0],
            0.0,
            Alternative::TwoSided,
            0.05
        ),
        Err(StatsError::NonFinite)
    );
    assert_eq!(
        paired_t_test(&[2.0, 3.0], &[1.0, 2.0], 0.0, Alternative::TwoSided, 0.05),
        Err(StatsError::ZeroVariance)
    );
}
