//! The statistics of the experiments: descriptive summaries, one-way ANOVA and paired t-tests
//! (two-sided, or one-sided against an improvement D0). The distributions are statrs's
//! `FisherSnedecor` and `StudentsT`; quantiles are statrs's (R type 8, median-unbiased).

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};
use statrs::statistics::{Data, Max, Min, OrderStatistics, Statistics};
use thiserror::Error;

/// Why a statistic could not be computed from the data.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum StatsError {
    #[error("needs at least {needed} {what}, got {got}")]
    TooFew {
        needed: usize,
        got: usize,
        what: &'static str,
    },
    #[error("the paired samples differ in length ({0} and {1})")]
    LengthMismatch(usize, usize),
    #[error("a value is not finite (an agent with tasks but zero cost has an infinite eta)")]
    NonFinite,
    #[error("the data have no variance, so the statistic is undefined")]
    ZeroVariance,
}

/// A statistic, or why it is not available (written as `{"unavailable": "reason"}`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Computed<T> {
    Value(T),
    Unavailable { unavailable: String },
}

impl<T> Computed<T> {
    pub fn unavailable(reason: impl Into<String>) -> Self {
        Computed::Unavailable {
            unavailable: reason.into(),
        }
    }

    /// The value, if there is one.
    pub fn value(&self) -> Option<&T> {
        match self {
            Computed::Value(v) => Some(v),
            Computed::Unavailable { .. } => None,
        }
    }
}

impl<T, E: std::fmt::Display> From<Result<T, E>> for Computed<T> {
    fn from(r: Result<T, E>) -> Self {
        match r {
            Ok(v) => Computed::Value(v),
            Err(e) => Computed::unavailable(e.to_string()),
        }
    }
}

/// Count, mean, sample standard deviation and the five numbers of a box plot, over the finite
/// values; `non_finite` counts the others (an infinite eta: tasks at zero cost).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Describe {
    pub n: usize,
    pub non_finite: usize,
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
}

/// Describe the finite `values` (NaN fields when there are none; `sd` is NaN for one value).
pub fn describe(values: &[f64]) -> Describe {
    let (kept, non_finite) = finite(values);
    if kept.is_empty() {
        let nan = f64::NAN;
        return Describe {
            n: 0,
            non_finite,
            mean: nan,
            sd: nan,
            min: nan,
            q1: nan,
            median: nan,
            q3: nan,
            max: nan,
        };
    }
    let mut data = Data::new(kept.clone());
    Describe {
        n: kept.len(),
        non_finite,
        mean: kept.iter().mean(),
        sd: kept.iter().std_dev(),
        min: data.min(),
        q1: data.lower_quartile(),
        median: data.median(),
        q3: data.upper_quartile(),
        max: data.max(),
    }
}

/// A one-way analysis of variance: H0, every group has the same mean.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Anova {
    pub groups: usize,
    pub n: usize,
    pub df_between: f64,
    pub df_within: f64,
    pub f: f64,
    /// The F value above which H0 is rejected at `alpha`.
    pub f_crit: f64,
    pub p: f64,
    pub alpha: f64,
    /// p < alpha.
    pub reject_h0: bool,
}

fn check_finite(values: &[f64]) -> Result<(), StatsError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(StatsError::NonFinite)
    }
}

/// The finite values of `v`, and how many were left out.
pub fn finite(v: &[f64]) -> (Vec<f64>, usize) {
    let kept: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let left = v.len() - kept.len();
    (kept, left)
}

/// The pairs (x[i], y[i]) where both are finite, and how many pairs were left out.
pub fn finite_pairs(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, usize) {
    let (kx, ky): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    let left = x.len().min(y.len()) - kx.len();
    (kx, ky, left)
}

/// One-way ANOVA of `groups` (at least two, with more values than groups in all).
pub fn one_way_anova(groups: &[Vec<f64>], alpha: f64) -> Result<Anova, StatsError> {
    let k = groups.len();
    if k < 2 {
        return Err(StatsError::TooFew {
            needed: 2,
            got: k,
            what: "groups",
        });
    }
    let n: usize = groups.iter().map(Vec::len).sum();
    if n <= k || groups.iter().any(Vec::is_empty) {
        return Err(StatsError::TooFew {
            needed: k + 1,
            got: n,
            what: "values in non-empty groups",
        });
    }
    for g in groups {
        check_finite(g)?;
    }
    let grand = groups.iter().flatten().mean();
    let (mut ss_between, mut ss_within) = (0.0, 0.0);
    for g in groups {
        let m = g.mean();
        ss_between += g.len() as f64 * (m - grand).powi(2);
        ss_within += g.iter().map(|v| (v - m).powi(2)).sum::<f64>();
    }
    let (df_between, df_within) = ((k - 1) as f64, (n - k) as f64);
    if ss_within == 0.0 {
        return Err(StatsError::ZeroVariance);
    }
    let f = (ss_between / df_between) / (ss_within / df_within);
    let dist = FisherSnedecor::new(df_between, df_within).expect("positive degrees of freedom");
    let p = dist.sf(f);
    Ok(Anova {
        groups: k,
        n,
        df_between,
        df_within,
        f,
        f_crit: dist.inverse_cdf(1.0 - alpha),
        p,
        alpha,
        reject_h0: p < alpha,
    })
}

/// The alternative hypothesis of a t-test on the mean difference d = x - y.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Alternative {
    /// H1: mean(d) != D0.
    TwoSided,
    /// H1: mean(d) > D0 (H0: mean(d) <= D0).
    Greater,
}

/// A paired t-test of d = x - y against D0.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TTest {
    pub n: usize,
    pub alternative: Alternative,
    pub mean_x: f64,
    pub mean_y: f64,
    pub mean_difference: f64,
    pub d0: f64,
    pub t: f64,
    pub dof: f64,
    /// The t value beyond which H0 is rejected at `alpha` (|t| for two-sided).
    pub t_crit: f64,
    pub p: f64,
    pub alpha: f64,
    /// p < alpha.
    pub reject_h0: bool,
}

/// Paired t-test of the differences `x[i] - y[i]` against `d0`.
pub fn paired_t_test(
    x: &[f64],
    y: &[f64],
    d0: f64,
    alternative: Alternative,
    alpha: f64,
) -> Result<TTest, StatsError> {
    if x.len() != y.len() {
        return Err(StatsError::LengthMismatch(x.len(), y.len()));
    }
    let n = x.len();
    if n < 2 {
        return Err(StatsError::TooFew {
            needed: 2,
            got: n,
            what: "pairs",
        });
    }
    check_finite(x)?;
    check_finite(y)?;
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    let mean = d.iter().mean();
    let sd = d.iter().std_dev();
    if sd == 0.0 {
        return Err(StatsError::ZeroVariance);
    }
    let dof = (n - 1) as f64;
    let t = (mean - d0) / (sd / (n as f64).sqrt());
    let dist = StudentsT::new(0.0, 1.0, dof).expect("positive degrees of freedom");
    let (p, t_crit) = match alternative {
        Alternative::TwoSided => (2.0 * dist.sf(t.abs()), dist.inverse_cdf(1.0 - alpha / 2.0)),
        Alternative::Greater => (dist.sf(t), dist.inverse_cdf(1.0 - alpha)),
    };
    Ok(TTest {
        n,
        alternative,
        mean_x: x.iter().mean(),
        mean_y: y.iter().mean(),
        mean_difference: mean,
        d0,
        t,
        dof,
        t_crit,
        p: p.min(1.0),
        alpha,
        reject_h0: p < alpha,
    })
}

/// A confidence interval of a mean.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Interval {
    pub low: f64,
    pub high: f64,
    /// Coverage, e.g. 0.95.
    pub level: f64,
}

/// The Student-t interval of the mean of the finite `values` (at least two, not all equal).
pub fn mean_ci(values: &[f64], level: f64) -> Result<Interval, StatsError> {
    let (v, _) = finite(values);
    if v.len() < 2 {
        return Err(StatsError::TooFew {
            needed: 2,
            got: v.len(),
            what: "finite values",
        });
    }
    let (mean, sd) = (v.iter().mean(), v.iter().std_dev());
    let dist = StudentsT::new(0.0, 1.0, (v.len() - 1) as f64).expect("positive degrees of freedom");
    let half = dist.inverse_cdf(0.5 + level / 2.0) * sd / (v.len() as f64).sqrt();
    Ok(Interval {
        low: mean - half,
        high: mean + half,
        level,
    })
}
