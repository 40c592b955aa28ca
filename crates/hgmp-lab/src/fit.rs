//! Least-squares polynomial surface z = sum c_ij x^i y^j over i + j <= degree (nalgebra's SVD),
//! with its coefficient of determination R^2; E2 and E3 fit it to the mean eta_t of each cell.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

/// Why a surface could not be fitted.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum FitError {
    #[error("a degree-{degree} surface has {terms} terms but there are only {points} points")]
    TooFewPoints {
        degree: u32,
        terms: usize,
        points: usize,
    },
    #[error("the points do not determine a degree-{degree} surface (rank {rank} of {terms})")]
    Degenerate {
        degree: u32,
        rank: usize,
        terms: usize,
    },
    #[error("a point is not finite")]
    NonFinite,
}

/// One term c x^x_power y^y_power.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Term {
    pub x_power: u32,
    pub y_power: u32,
    pub coefficient: f64,
}

/// A fitted surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SurfaceFit {
    pub degree: u32,
    /// By total degree, then falling power of x: 1, x, y, x^2, x y, y^2, ...
    pub terms: Vec<Term>,
    pub points: usize,
    /// 1 - SS_res / SS_tot over the fitted points (NaN when z is constant).
    pub r_squared: f64,
}

impl SurfaceFit {
    /// The surface at (x, y).
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.terms
            .iter()
            .map(|t| t.coefficient * x.powi(t.x_power as i32) * y.powi(t.y_power as i32))
            .sum()
    }
}

/// The powers (i, j) of the terms of a degree-`degree` surface, in `SurfaceFit::terms` order.
pub fn powers(degree: u32) -> Vec<(u32, u32)> {
    (0..=degree)
        .flat_map(|d| (0..=d).rev().map(move |i| (i, d - i)))
        .collect()
}

/// Fit a degree-`degree` surface to the points (x, y, z) by least squares.
pub fn fit_surface(points: &[(f64, f64, f64)], degree: u32) -> Result<SurfaceFit, FitError> {
    let powers = powers(degree);
    let (n, m) = (points.len(), powers.len());
    if n < m {
        return Err(FitError::TooFewPoints {
            degree,
            terms: m,
            points: n,
        });
    }
    if points
        .iter()
        .any(|&(x, y, z)| !(x.is_finite() && y.is_finite() && z.is_finite()))
    {
        return Err(FitError::NonFinite);
    }
    let a = DMatrix::from_fn(n, m, |r, c| {
        let (x, y, _) = points[r];
        let (i, j) = powers[c];
        x.powi(i as i32) * y.powi(j as i32)
    });
    let z = DVector::from_iterator(n, points.iter().map(|p| p.2));
    let svd = a.clone().svd(true, true);
    let eps = 1e-12 * svd.singular_values.max();
    let rank = svd.rank(eps);
    if rank < m {
        return Err(FitError::Degenerate {
            degree,
            rank,
            terms: m,
        });
    }
    let c = svd
        .solve(&z, eps)
        .expect("the SVD was computed with both U and V^T");
    let fitted = &a * &c;
    let mean = z.mean();
    let ss_res: f64 = z
        .iter()
        .zip(fitted.iter())
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    let ss_tot: f64 = z.iter().map(|v| (v - mean).powi(2)).sum();
    let r_squared = if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else {
        f64::NAN
    };
    Ok(SurfaceFit {
        degree,
        terms: powers
            .iter()
            .zip(c.iter())
            .map(|(&(x_power, y_power), &coefficient)| Term {
                x_power,
                y_power,
                coefficient,
            })
            .collect(),
        points: n,
        r_squared,
    })
}
