//! Figs. 7 and 8: the mean eta_t of every (alpha, beta) cell as a heatmap, with contour lines
//! (marching squares) of the fitted polynomial surface and a colour bar.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, chart, label_font, padded, tick_font};
use crate::experiments::margins;

pub struct Heatmap<'a> {
    stats: &'a margins::Stats,
    role: &'static str,
}

impl<'a> Heatmap<'a> {
    pub fn new(stats: &'a margins::Stats, role: &'static str) -> Self {
        Heatmap { stats, role }
    }
}

/// Viridis, sampled at 5 stops and interpolated linearly; `t` in [0, 1].
pub(super) fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let u = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * u).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The sorted distinct values and the smallest gap between them (1 for one value).
fn axis(values: impl Iterator<Item = f64>) -> (Vec<f64>, f64) {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    let step = v
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    (v, if step.is_finite() { step } else { 1.0 })
}

/// The segments of the level-`level` contour of `z` (values at xs[i], ys[j], `z[i][j]`).
fn contour(xs: &[f64], ys: &[f64], z: &[Vec<f64>], level: f64) -> Vec<[(f64, f64); 2]> {
    let mut out = Vec::new();
    for i in 0..xs.len().saturating_sub(1) {
        for j in 0..ys.len().saturating_sub(1) {
            // Corners counter-clockwise from (i, j).
            let c = [
                (xs[i], ys[j], z[i][j]),
                (xs[i + 1], ys[j], z[i + 1][j]),
                (xs[i + 1], ys[j + 1], z[i + 1][j + 1]),
                (xs[i], ys[j + 1], z[i][j + 1]),
            ];
            let mut points = Vec::new();
            for k in 0..4 {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                let (da, db) = (a.2 - level, b.2 - level);
                if da.is_finite() && db.is_finite() && (da < 0.0) != (db < 0.0) {
                    let t = da / (da - db);
                    points.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
            for p in points.chunks_exact(2) {
                out.push([p[0], p[1]]);
            }
        }
    }
    out
}

impl Figure for Heatmap<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let s = self.stats;
        let (xs, dx) = axis(s.cells.iter().map(|c| c.x));
        let (ys, dy) = axis(s.cells.iter().map(|c| c.y));
        let (x0, x1) = (
            xs.first().copied().unwrap_or(0.0),
            xs.last().copied().unwrap_or(1.0),
        );
        let (y0, y1) = (
            ys.first().copied().unwrap_or(0.0),
            ys.last().copied().unwrap_or(1.0),
        );
        let z = padded(s.cells.iter().map(|c| c.mean_eta_t));
        let (zlo, zhi) = (z.start, z.end);
        let norm = |v: f64| (v - zlo) / (zhi - zlo);
        let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 150);
        let fig = if self.role == "gatherers" { 7 } else { 8 };
        let title = format!("Fig. {fig}: mean eta_t over the {}' margins", self.role);
        let mut c = chart(&main, &title)
            .build_cartesian_2d(x0 - dx / 2.0..x1 + dx / 2.0, y0 - dy / 2.0..y1 + dy / 2.0)?;
        let short = if self.role == "gatherers" { "g" } else { "h" };
        c.configure_mesh()
            .disable_mesh()
            .x_desc(format!("alpha_{short} ({})", s.x))
            .y_desc(format!("beta_{short} ({})", s.y))
            .label_style(tick_font())
            .axis_desc_style(label_font())
            .draw()?;
        c.draw_series(s.cells.iter().map(|cell| {
            let color = if cell.mean_eta_t.is_finite() {
                viridis(norm(cell.mean_eta_t))
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new(
                [
                    (cell.x - dx / 2.0, cell.y - dy / 2.0),
                    (cell.x + dx / 2.0, cell.y + dy / 2.0),
                ],
                color.filled(),
            )
        }))?;
        if let Some(fit) = s.fit.value() {
            const N: usize = 80;
            let gx: Vec<f64> = (0..=N)
                .map(|i| x0 + (x1 - x0) * i as f64 / N as f64)
                .collect();
            let gy: Vec<f64> = (0..=N)
                .map(|j| y0 + (y1 - y0) * j as f64 / N as f64)
                .collect();
            let gz: Vec<Vec<f64>> = gx
                .iter()
                .map(|&x| gy.iter().map(|&y| fit.eval(x, y)).collect())
                .collect();
            let range = padded(gz.iter().flatten().copied());
            const LEVELS: usize = 8;
            let mut first = true;
            for k in 0..LEVELS {
                let level =
                    range.start + (range.end - range.start) * (k as f64 + 0.5) / LEVELS as f64;
                let segments = contour(&gx, &gy, &gz, level);
                let series = c.draw_series(
                    segments
                        .iter()
                        .map(|s| PathElement::new(s.to_vec(), WHITE.stroke_width(2))),
                )?;
                if first && !segments.is_empty() {
                    first = false;
                    series
                        .label(format!(
                            "fitted surface contours, white (degree {}, R^2 = {:.3})",
                            fit.degree, fit.r_squared
                        ))
                        .legend(|(x, y)| {
                            PathElement::new([(x, y), (x + 24, y)], BLACK.stroke_width(2))
                        });
                }
                if let Some(seg) = segments.get(segments.len() / 2) {
                    let at = ((seg[0].0 + seg[1].0) / 2.0, (seg[0].1 + seg[1].1) / 2.0);
                    c.draw_series([Text::new(
                        format!("{level:.3}"),
                        at,
                        tick_font().color(&WHITE),
                    )])?;
                }
            }
        }
        if let Some(best) = &s.best {
            c.draw_series([Cross::new((best.x, best.y), 8, RED.stroke_width(3))])?
                .label(format!(
                    "best cell ({}, {}): {:.3}",
                    best.x, best.y, best.mean_eta_t
                ))
                .legend(|(x, y)| Cross::new((x + 9, y), 7, RED.stroke_width(3)));
        }
        super::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        colour_bar(&bar, zlo, zhi)
    }
}

/// The viridis colour bar of values `zlo..zhi`, on `bar` (the right strip of a heatmap).
pub(super) fn colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    zlo: f64,
    zhi: f64,
) -> Drawn<DB> {
    let mut b = ChartBuilder::on(bar)
        .margin_top(60)
        .margin_bottom(80)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, zlo..zhi)?;
    b.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("mean eta_t")
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .draw()?;
    const STEPS: usize = 100;
    b.draw_series((0..STEPS).map(|i| {
        let (lo, hi) = (i as f64 / STEPS as f64, (i + 1) as f64 / STEPS as f64);
        let (v0, v1) = (zlo + (zhi - zlo) * lo, zlo + (zhi - zlo) * hi);
        Rectangle::new([(0.0, v0), (1.0, v1)], viridis((lo + hi) / 2.0).filled())
    }))?;
    Ok(())
}
