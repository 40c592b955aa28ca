//! Fig. 12: the scheme's eta_t against rho_h / rho_g for q_max 1, 4 and 10, the single-type
//! baselines as horizontal lines, and where each curve crosses each baseline.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, PALETTE, chart, headroom, label_font, padded, tick_font};
use crate::experiments::single_type;

pub struct SingleType<'a> {
    pub stats: &'a single_type::Stats,
}

const BASELINES: [RGBColor; 2] = [RGBColor(60, 60, 60), RGBColor(150, 150, 150)];

impl Figure for SingleType<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let s = self.stats;
        let y = headroom(padded(
            s.curves
                .iter()
                .flat_map(|c| c.mean_eta_t.iter().copied())
                .chain(s.baselines.iter().map(|b| b.mean_eta_t)),
        ));
        let title = format!(
            "Fig. 12: scheme vs single-type baseline (rho_g = {})",
            s.rho_gatherer
        );
        let mut c = chart(root, &title).build_cartesian_2d(0.0..1.0, y)?;
        c.configure_mesh()
            .x_desc("rho_h / rho_g")
            .y_desc("mean eta_t")
            .label_style(tick_font())
            .axis_desc_style(label_font())
            .draw()?;
        for (i, b) in s.baselines.iter().enumerate() {
            let color = BASELINES[i % BASELINES.len()];
            if !b.mean_eta_t.is_finite() {
                continue;
            }
            let style = color.stroke_width(2);
            c.draw_series(DashedLineSeries::new(
                [(0.0, b.mean_eta_t), (1.0, b.mean_eta_t)],
                12,
                8,
                style,
            ))?
            .label(format!("single-type, {} generalists", b.generalists))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], style));
        }
        for (i, curve) in s.curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let points: Vec<(f64, f64)> = s
                .ratios
                .iter()
                .zip(&curve.mean_eta_t)
                .filter(|p| p.1.is_finite())
                .map(|(&r, &e)| (r, e))
                .collect();
            c.draw_series(LineSeries::new(points.clone(), color.stroke_width(3)))?
                .label(format!("hunter-gatherer, q_max = {}", curve.q_max))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 24, y)], color.stroke_width(3))
                });
            c.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
        }
        let mut marked = false;
        let mut shown: Vec<u32> = Vec::new();
        for x in &s.crossings {
            let (Some(ratio), Some(b)) = (
                x.ratio,
                s.baselines.iter().find(|b| b.generalists == x.generalists),
            ) else {
                continue;
            };
            let before = shown.iter().filter(|&&g| g == x.generalists).count();
            shown.push(x.generalists);
            let at = (ratio, b.mean_eta_t);
            let series = c.draw_series([EmptyElement::at(at)
                + Cross::new((0, 0), 9, RED.stroke_width(3))
                + Text::new(
                    format!("{ratio:.2}"),
                    (
                        if ratio > 0.93 { -44 } else { 8 },
                        if before % 2 == 0 { -28 } else { 10 },
                    ),
                    tick_font().color(&RED),
                )])?;
            if !marked {
                marked = true;
                series
                    .label("crossing (ratio)")
                    .legend(|(x, y)| Cross::new((x + 9, y), 7, RED.stroke_width(3)));
            }
        }
        super::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}
