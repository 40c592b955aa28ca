//! E7's figure: eta_t (top) and tasks gathered (bottom) against the kill rate, hunters killed
//! (left) and gatherers killed (right), one line per restart policy and recovery window, each
//! point its cell's mean with its own 95% interval (the sharper paired comparison is in the
//! summary); rate 0 is the mission without faults.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{CellStats, Policy, RATES, Stats, WINDOWS};
use crate::figures::{Drawn, Figure, PALETTE, label_font, legend, padded, tick_font};
use hgmp_model::messages::Role;

pub struct Loss<'a> {
    pub stats: &'a Stats,
}

/// (x position, mean, low, high) of a metric of a cell.
fn point(x: f64, c: &CellStats, gathered: bool) -> (f64, f64, f64, f64) {
    let (m, ci) = if gathered {
        (c.gathered, c.gathered_ci.value())
    } else {
        (c.eta_t, c.eta_t_ci.value())
    };
    let (lo, hi) = ci.map_or((m, m), |i| (i.low, i.high));
    (x, m, lo, hi)
}

impl Figure for Loss<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let panels = root.split_evenly((2, 2));
        for (i, area) in panels.iter().enumerate() {
            let role = if i % 2 == 0 {
                Role::Hunter
            } else {
                Role::Gatherer
            };
            panel(area, self.stats, role, i >= 2)?;
        }
        Ok(())
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &Stats,
    role: Role,
    gathered: bool,
) -> Drawn<DB> {
    let base = &s.cells[0];
    let grid: Vec<f64> = std::iter::once(0.0).chain(RATES).collect();
    let mut lines = Vec::new();
    for policy in Policy::ALL {
        for window in WINDOWS {
            let mut p = vec![point(0.0, base, gathered)];
            for (k, rate) in RATES.iter().enumerate() {
                if let Some(c) = s.cells.iter().find(|c| {
                    c.setting.role == Some(role)
                        && c.setting.rate == *rate
                        && c.setting.policy == policy
                        && c.setting.window == window
                }) {
                    p.push(point(k as f64 + 1.0, c, gathered));
                }
            }
            lines.push((format!("{}, window {window}", policy.name()), p));
        }
    }
    let y = padded(
        lines
            .iter()
            .flat_map(|l| l.1.iter().flat_map(|q| [q.2, q.3])),
    );
    // Room above the intervals for the six-line legend, so it hides no point.
    let y = y.start..y.end + 0.75 * (y.end - y.start);
    let title = format!(
        "E7: {} against the kill rate of {}s",
        if gathered { "tasks gathered" } else { "eta_t" },
        role.name()
    );
    let mut b = ChartBuilder::on(area);
    b.caption(title, tick_font())
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60);
    let mut c = b.build_cartesian_2d(-0.3..grid.len() as f64 - 0.7, y)?;
    let names: Vec<String> = grid.iter().map(|r| format!("{r}")).collect();
    c.configure_mesh()
        .x_labels(grid.len())
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-9 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc("kills per tick (a random agent of the role)")
        .y_desc(if gathered {
            "mean gathered (unpaired 95%)"
        } else {
            "mean eta_t (unpaired 95%)"
        })
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .draw()?;
    let n = lines.len() as f64;
    for (i, (label, p)) in lines.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let dx = (i as f64 - (n - 1.0) / 2.0) * 0.04;
        c.draw_series(LineSeries::new(
            p.iter().map(|q| (q.0 + dx, q.1)),
            color.stroke_width(2),
        ))?
        .label(label.clone())
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        c.draw_series(
            p.iter()
                .map(|q| PathElement::new([(q.0 + dx, q.2), (q.0 + dx, q.3)], color)),
        )?;
        c.draw_series(
            p.iter()
                .map(|q| Circle::new((q.0 + dx, q.1), 3, color.filled())),
        )?;
    }
    legend(&mut c, SeriesLabelPosition::UpperRight)
}
