//! The surface fit recovers a known polynomial exactly and a noisy one approximately.

use hgmp_lab::fit::{FitError, fit_surface, powers};

fn grid(f: impl Fn(f64, f64) -> f64) -> Vec<(f64, f64, f64)> {
    let mut pts = Vec::new();
    for i in 0..=20 {
        for j in 0..=20 {
            let (x, y) = (i as f64 * 0.5 / 20.0, j as f64 * 0.5 / 20.0);
            pts.push((x, y, f(x, y)));
        }
    }
    pts
}

/// A cubic in x and y with every term present.
fn cubic(x: f64, y: f64) -> f64 {
    0.03 + 0.2 * x - 0.1 * y - 0.5 * x * x + 0.3 * x * y + 0.25 * y * y + 0.4 * x.powi(3)
        - 0.2 * x * x * y
        + 0.1 * x * y * y
        - 0.3 * y.powi(3)
}

#[test]
fn term_order() {
    assert_eq!(
        powers(2),
        vec![(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    );
    assert_eq!(powers(3).len(), 10);
}

#[test]
fn recovers_a_cubic_exactly() {
    let fit = fit_surface(&grid(cubic), 3).unwrap();
    let want = [0.03, 0.2, -0.1, -0.5, 0.3, 0.25, 0.4, -0.2, 0.1, -0.3];
    for (t, w) in fit.terms.iter().zip(want) {
        assert!((t.coefficient - w).abs() < 1e-9, "{t:?} vs {w}");
    }
    assert!((fit.r_squared - 1.0).abs() < 1e-12, "R^2 {}", fit.r_squared);
    assert_eq!(fit.points, 441);
    assert!((fit.eval(0.3, 0.1) - cubic(0.3, 0.1)).abs() < 1e-12);
}

#[test]
fn a_higher_degree_fits_a_cubic_exactly_too() {
    let fit = fit_surface(&grid(cubic), 5).unwrap();
    assert!((fit.r_squared - 1.0).abs() < 1e-10);
    for t in fit.terms.iter().filter(|t| t.x_power + t.y_power > 3) {
        assert!(t.coefficient.abs() < 1e-6, "{t:?}");
    }
}

#[test]
fn fits_a_noisy_cubic_approximately() {
    // Deterministic noise: a fixed pseudo-random sequence (splitmix-like), amplitude 0.002.
    let mut state: u64 = 12345;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.004
    };
    let pts: Vec<_> = grid(cubic)
        .into_iter()
        .map(|(x, y, z)| (x, y, z + noise()))
        .collect();
    let fit = fit_surface(&pts, 3).unwrap();
    assert!(
        fit.r_squared > 0.9 && fit.r_squared < 1.0,
        "R^2 {}",
        fit.r_squared
    );
    let max_err = (0..=10)
        .flat_map(|i| (0..=10).map(move |j| (i as f64 * 0.05, j as f64 * 0.05)))
        .map(|(x, y)| (fit.eval(x, y) - cubic(x, y)).abs())
        .fold(0.0, f64::max);
    assert!(max_err < 0.002, "max error {max_err}");
}

#[test]
fn too_few_or_degenerate_points_are_refused() {
    let pts = vec![(0.0, 0.0, 1.0), (1.0, 0.0, 2.0), (0.0, 1.0, 3.0)];
    assert!(matches!(
        fit_surface(&pts, 2),
        Err(FitError::TooFewPoints { .. })
    ));
    // All on the line y = 0: no y term can be determined.
    let line: Vec<_> = (0..20).map(|i| (i as f64, 0.0, i as f64)).collect();
    assert!(matches!(
        fit_surface(&line, 2),
        Err(FitError::Degenerate { .. })
    ));
}
