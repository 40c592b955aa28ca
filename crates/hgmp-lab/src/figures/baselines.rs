//! E8's figure, one per map: grouped bars of the mean eta_t with 95% t intervals, a panel per
//! network, a group per allocator and a bar per fault schedule (solid: the first, lighter: the
//! next). Every panel has the same y axis, from 0, so that panels compare.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, PALETTE, label_font, label_of, tick_font, title_font};
use crate::experiments::baselines::{CellStats, Stats};

pub struct Bars<'a> {
    pub stats: &'a Stats,
    pub map: &'a str,
}

/// The distinct values of `f` over the cells of the map, in order of appearance.
fn levels<'a>(cells: &[&'a CellStats], f: impl Fn(&'a CellStats) -> &'a str) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for c in cells {
        let v = f(c);
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// A bar's mean and interval (the mean alone where there is no interval).
fn bar(c: &CellStats) -> (f64, f64, f64) {
    let m = c.eta_t.mean;
    c.eta_t_ci
        .value()
        .map_or((m, m, m), |ci| (m, ci.low, ci.high))
}

impl Figure for Bars<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let cells: Vec<&CellStats> = self
            .stats
            .cells
            .iter()
            .filter(|c| c.labels.map == self.map)
            .collect();
        let networks = levels(&cells, |c| c.labels.network.as_str());
        let allocators = levels(&cells, |c| c.labels.allocator.as_str());
        let faults = levels(&cells, |c| c.labels.faults.as_str());
        let top = cells
            .iter()
            .map(|c| bar(c).2)
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let y = 0.0..if top > 0.0 { top * 1.15 } else { 1.0 };
        let title = format!(
            "E8: mean eta_t per allocator, map {} (95% t intervals)",
            self.map
        );
        let (head, body) = root.split_vertically(50);
        head.titled(&title, title_font())?;
        let cols = networks.len().clamp(1, 2);
        let rows = networks.len().div_ceil(cols).max(1);
        let panels = body.split_evenly((rows, cols));
        for (network, area) in networks.iter().zip(&panels) {
            let mine: Vec<&CellStats> = cells
                .iter()
                .copied()
                .filter(|c| c.labels.network == *network)
                .collect();
            panel(area, network, &mine, &allocators, &faults, y.clone())?;
        }
        Ok(())
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    network: &str,
    cells: &[&CellStats],
    allocators: &[&str],
    faults: &[&str],
    y: std::ops::Range<f64>,
) -> Drawn<DB> {
    let n = allocators.len().max(1);
    let mut b = ChartBuilder::on(area);
    b.caption(format!("network: {network}"), label_font())
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70);
    let mut c = b.build_cartesian_2d(-0.5..n as f64 - 0.5, y)?;
    let names: Vec<String> = allocators.iter().map(|a| a.to_string()).collect();
    let fmt = |x: &f64| label_of(&names, *x);
    c.configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&fmt)
        .y_desc("mean eta_t")
        .label_style(tick_font())
        .axis_desc_style(tick_font())
        .draw()?;
    let k = faults.len().max(1) as f64;
    let width = 0.8 / k;
    for cell in cells {
        let Some(i) = allocators.iter().position(|a| *a == cell.labels.allocator) else {
            continue;
        };
        let j = faults
            .iter()
            .position(|f| *f == cell.labels.faults)
            .unwrap_or(0);
        let (mean, lo, hi) = bar(cell);
        if !mean.is_finite() {
            continue;
        }
        let left = i as f64 - 0.4 + width * j as f64;
        let (l, r, m) = (left + 0.05 * width, left + 0.95 * width, left + width / 2.0);
        let color = PALETTE[i % PALETTE.len()];
        let fill = if j == 0 {
            color.filled()
        } else {
            color.mix(0.45).filled()
        };
        c.draw_series([
            Rectangle::new([(l, 0.0), (r, mean)], fill),
            Rectangle::new([(l, 0.0), (r, mean)], color.stroke_width(1)),
        ])?;
        let cap = width / 5.0;
        c.draw_series(
            [
                vec![(m, lo), (m, hi)],
                vec![(m - cap, lo), (m + cap, lo)],
                vec![(m - cap, hi), (m + cap, hi)],
            ]
            .into_iter()
            .map(|p| PathElement::new(p, BLACK.stroke_width(2))),
        )?;
    }
    if faults.len() > 1 {
        for (j, f) in faults.iter().enumerate() {
            let shade = if j == 0 { 1.0 } else { 0.45 };
            c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(format!("faults: {f}"))
                .legend(move |(x, y)| {
                    Rectangle::new(
                        [(x, y - 6), (x + 18, y + 6)],
                        BLACK.mix(shade * 0.6).filled(),
                    )
                });
        }
        // Above the decentralised allocators' bars, the lowest of a panel; `central`'s, the
        // highest, are last.
        super::legend(&mut c, SeriesLabelPosition::UpperMiddle)?;
    }
    Ok(())
}
