//! Fig. 11: the mean eta_t(tau) of the missions of q_max 1, 4 and 10.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, PALETTE, chart, label_font, padded, tick_font};
use crate::experiments::queue;

pub struct Convergence<'a> {
    pub stats: &'a queue::Stats,
}

impl Figure for Convergence<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let curves = &self.stats.convergence;
        let last = curves
            .iter()
            .flat_map(|c| c.ticks.iter().copied())
            .max()
            .unwrap_or(1) as f64;
        let y = padded(curves.iter().flat_map(|c| c.mean_eta_t.iter().copied()));
        let mut c = chart(root, "Fig. 11: convergence of eta_t over the mission")
            .build_cartesian_2d(0.0..last, y)?;
        c.configure_mesh()
            .x_desc("tick tau")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_desc("mean eta_t(tau)")
            .label_style(tick_font())
            .axis_desc_style(label_font())
            .draw()?;
        for (i, curve) in curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let points: Vec<(f64, f64)> = curve
                .ticks
                .iter()
                .zip(&curve.mean_eta_t)
                .filter(|p| p.1.is_finite())
                .map(|(&t, &e)| (t as f64, e))
                .collect();
            c.draw_series(LineSeries::new(points, color.stroke_width(3)))?
                .label(format!("q_max = {}", curve.q_max))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 24, y)], color.stroke_width(3))
                });
        }
        super::legend(&mut c, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}
