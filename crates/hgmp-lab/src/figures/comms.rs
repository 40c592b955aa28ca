//! E6's figures: eta_t and the tasks gathered against latency (one line per loss, with the
//! half point), the latency x loss heatmap of eta_t, and eta_t against range. Latency, loss and range are drawn on
//! category axes (their grids are not evenly spaced), the values written on the ticks.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::margins::{colour_bar, viridis};
use super::{Drawn, Figure, PALETTE, chart, headroom, label_font, label_of, padded, tick_font};
use crate::experiments::comms::{self, CellStats, Half};
use crate::stats::Interval;

/// The cells at unlimited range with this loss, by latency.
fn at_loss(s: &comms::Stats, loss: f64) -> Vec<&CellStats> {
    let mut v: Vec<&CellStats> = s
        .cells
        .iter()
        .filter(|c| c.range.is_none() && c.loss == loss)
        .collect();
    v.sort_by_key(|c| c.latency);
    v
}

/// The distinct values of `f` over the cells, sorted.
fn distinct(s: &comms::Stats, f: impl Fn(&CellStats) -> f64) -> Vec<f64> {
    let mut v: Vec<f64> = s.cells.iter().map(f).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// The position of `x` on a category axis of `grid` (piecewise linear between categories).
fn position(grid: &[f64], x: f64) -> f64 {
    for (i, w) in grid.windows(2).enumerate() {
        if x <= w[1] {
            return i as f64 + (x - w[0]) / (w[1] - w[0]);
        }
    }
    (grid.len().saturating_sub(1)) as f64
}

/// A cell on a chart: (x, mean, low, high of its 95% interval).
type Point = (f64, f64, f64, f64);

/// Which mean a chart shows.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    EtaT,
    Gathered,
}

impl Metric {
    fn of(self, c: &CellStats) -> (f64, Option<&Interval>) {
        match self {
            Metric::EtaT => (c.eta_t.mean, c.eta_t_ci.value()),
            Metric::Gathered => (c.gathered, c.gathered_ci.value()),
        }
    }
}

/// The metric's mean with its 95% interval as a whisker.
fn points(cells: &[&CellStats], m: Metric, x: impl Fn(usize, &CellStats) -> f64) -> Vec<Point> {
    cells
        .iter()
        .enumerate()
        .filter(|(_, c)| m.of(c).0.is_finite())
        .map(|(i, c)| {
            let (mean, ci) = m.of(c);
            let (lo, hi) = ci.map_or((mean, mean), |ci| (ci.low, ci.high));
            (x(i, c), mean, lo, hi)
        })
        .collect()
}

/// A vertical whisker from `lo` to `hi` at `x`, with caps `half_cap` wide either side.
fn whisker(
    x: f64,
    lo: f64,
    hi: f64,
    half_cap: f64,
    color: RGBColor,
) -> [PathElement<(f64, f64)>; 3] {
    let style = color.stroke_width(2);
    [
        PathElement::new([(x, lo), (x, hi)], style),
        PathElement::new([(x - half_cap, lo), (x + half_cap, lo)], style),
        PathElement::new([(x - half_cap, hi), (x + half_cap, hi)], style),
    ]
}

/// From 0 (where a failing network takes eta_t, and where half of it must show) to the top.
fn y_range(p: &[Point]) -> std::ops::Range<f64> {
    headroom(padded(p.iter().flat_map(|q| [0.0, q.2, q.3])))
}

pub struct Latency<'a> {
    pub stats: &'a comms::Stats,
    pub metric: Metric,
}

impl Figure for Latency<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let s = self.stats;
        let grid: Vec<f64> = distinct(s, |c| c.latency as f64);
        let names: Vec<String> = grid.iter().map(|v| format!("{v}")).collect();
        let lines: Vec<(f64, Vec<Point>)> = distinct(s, |c| c.loss)
            .into_iter()
            .map(|loss| {
                let cells = at_loss(s, loss);
                let p = points(&cells, self.metric, |_, c| {
                    position(&grid, c.latency as f64)
                });
                (loss, p)
            })
            .filter(|l| !l.1.is_empty())
            .collect();
        let all: Vec<_> = lines.iter().flat_map(|l| l.1.iter().copied()).collect();
        let n = grid.len().max(1) as f64;
        let (title, y_desc, half) = match self.metric {
            Metric::EtaT => (
                "E6: eta_t against latency, one line per loss",
                "mean eta_t (95% interval)",
                &s.half_latency,
            ),
            Metric::Gathered => (
                "E6: tasks gathered against latency, one line per loss",
                "mean tasks gathered (95% interval)",
                &s.gathered_half_latency,
            ),
        };
        let mut c = chart(root, title).build_cartesian_2d(-0.3..n - 0.7, y_range(&all))?;
        c.configure_mesh()
            .x_labels(grid.len())
            .x_label_formatter(&|x| label_of(&names, *x))
            .x_desc("latency, both directions (ticks); unlimited range")
            .y_desc(y_desc)
            .label_style(tick_font())
            .axis_desc_style(label_font())
            .draw()?;
        for (i, (loss, p)) in lines.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let dx = (i as f64 - (lines.len() as f64 - 1.0) / 2.0) * 0.03;
            c.draw_series(LineSeries::new(
                p.iter().map(|q| (q.0 + dx, q.1)),
                color.stroke_width(3),
            ))?
            .label(format!("loss {loss}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], color.stroke_width(3)));
            c.draw_series(
                p.iter()
                    .flat_map(|q| whisker(q.0 + dx, q.2, q.3, 0.04, color)),
            )?;
            c.draw_series(
                p.iter()
                    .map(|q| Circle::new((q.0 + dx, q.1), 4, color.filled())),
            )?;
        }
        if let Some(h) = half.value() {
            half_marks(&mut c, h, &grid)?;
        }
        super::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

/// Half of the perfect network's eta_t as a dashed line, and where the loss-0 curve meets it,
/// with the bootstrap interval.
fn half_marks<DB: DrawingBackend>(
    c: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    h: &Half,
    grid: &[f64],
) -> Drawn<DB> {
    let x1 = grid.len().saturating_sub(1) as f64;
    let style = BLACK.mix(0.6).stroke_width(2);
    c.draw_series(DashedLineSeries::new(
        [(-0.3, h.half), (x1 + 0.3, h.half)],
        10,
        6,
        style,
    ))?
    .label(format!(
        "half of the perfect network's, loss 0 ({})",
        if h.half >= 1.0 {
            format!("{:.1}", h.half)
        } else {
            format!("{:.4}", h.half)
        }
    ))
    .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], style));
    if let Some(at) = h.at {
        let p = position(grid, at);
        let lo = h.ci_low.map_or(p, |v| position(grid, v));
        let hi = h.ci_high.map_or(x1 + 0.3, |v| position(grid, v));
        let y = h.half;
        let r = c.y_range();
        let (y0, y1) = (r.start, r.end);
        let cap = (y1 - y0) * 0.015;
        c.draw_series([
            PathElement::new([(lo, y), (hi, y)], RED.stroke_width(3)),
            PathElement::new([(lo, y - cap), (lo, y + cap)], RED.stroke_width(3)),
            PathElement::new([(hi, y - cap), (hi, y + cap)], RED.stroke_width(3)),
        ])?;
        let open = if h.ci_high.is_none() {
            " (upper: beyond the grid)"
        } else {
            ""
        };
        c.draw_series([Cross::new((p, h.half), 9, RED.stroke_width(3))])?
            .label(format!(
                "falls to half at {} {at:.2} (95% bootstrap {}..{}){open}",
                h.axis,
                h.ci_low.map_or("-".into(), |v| format!("{v:.2}")),
                h.ci_high.map_or("-".into(), |v| format!("{v:.2}")),
            ))
            .legend(|(x, y)| Cross::new((x + 9, y), 7, RED.stroke_width(3)));
    } else {
        let last = h.grid.last().copied().unwrap_or(0.0);
        c.draw_series(std::iter::empty::<Cross<(f64, f64), i32>>())?
            .label(format!(
                "never half up to {} {last} ({} of {} resamples)",
                h.axis, h.resamples_beyond_grid, h.bootstrap.resamples
            ))
            .legend(|(x, y)| Cross::new((x + 9, y), 7, RED.stroke_width(3)));
    }
    Ok(())
}

pub struct Heatmap<'a> {
    pub stats: &'a comms::Stats,
}

impl Figure for Heatmap<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let s = self.stats;
        let cells: Vec<&CellStats> = s.cells.iter().filter(|c| c.range.is_none()).collect();
        let lat: Vec<f64> = distinct(s, |c| c.latency as f64);
        let loss: Vec<f64> = distinct(s, |c| c.loss);
        let (lat_names, loss_names): (Vec<String>, Vec<String>) = (
            lat.iter().map(|v| format!("{v}")).collect(),
            loss.iter().map(|v| format!("{v}")).collect(),
        );
        let z = padded(cells.iter().map(|c| c.eta_t.mean));
        let (zlo, zhi) = (z.start, z.end);
        let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 150);
        let mut c = chart(
            &main,
            "E6: mean eta_t over latency and loss (unlimited range)",
        )
        .build_cartesian_2d(-0.5..lat.len() as f64 - 0.5, -0.5..loss.len() as f64 - 0.5)?;
        c.configure_mesh()
            .disable_mesh()
            .x_labels(lat.len())
            .y_labels(loss.len())
            .x_label_formatter(&|x| label_of(&lat_names, *x))
            .y_label_formatter(&|y| label_of(&loss_names, *y))
            .x_desc("latency, both directions (ticks)")
            .y_desc("loss probability")
            .label_style(tick_font())
            .axis_desc_style(label_font())
            .draw()?;
        let at = |c: &CellStats| {
            let i = lat.iter().position(|&v| v == c.latency as f64).unwrap_or(0) as f64;
            let j = loss.iter().position(|&v| v == c.loss).unwrap_or(0) as f64;
            (i, j)
        };
        c.draw_series(cells.iter().map(|cell| {
            let (i, j) = at(cell);
            let color = if cell.eta_t.mean.is_finite() {
                viridis((cell.eta_t.mean - zlo) / (zhi - zlo))
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new([(i - 0.5, j - 0.5), (i + 0.5, j + 0.5)], color.filled())
        }))?;
        c.draw_series(cells.iter().map(|cell| {
            let (i, j) = at(cell);
            let dark = (cell.eta_t.mean - zlo) / (zhi - zlo) < 0.6;
            let color: &'static RGBColor = if dark { &WHITE } else { &BLACK };
            Text::new(
                format!("{:.4}", cell.eta_t.mean),
                (i - 0.22, j + 0.05),
                tick_font().color(color),
            )
        }))?;
        colour_bar(&bar, zlo, zhi)
    }
}

pub struct Range<'a> {
    pub stats: &'a comms::Stats,
}

impl Figure for Range<'_> {
    /// Two panels, eta_t above and the tasks gathered below: the ratio hides the collapse.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let panels = root.split_evenly((2, 1));
        range_panel(&panels[0], self.stats, Metric::EtaT)?;
        range_panel(&panels[1], self.stats, Metric::Gathered)
    }
}

fn range_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &comms::Stats,
    metric: Metric,
) -> Drawn<DB> {
    // Unlimited first, then the ranges from the largest down.
    let mut ranges: Vec<Option<f64>> = comms::RANGES
        .iter()
        .copied()
        .filter(|r| s.cells.iter().any(|c| c.range == *r))
        .collect();
    ranges.sort_by(|a, b| {
        b.unwrap_or(f64::INFINITY)
            .total_cmp(&a.unwrap_or(f64::INFINITY))
    });
    let names: Vec<String> = ranges
        .iter()
        .map(|r| r.map_or("unlimited".into(), |v| format!("{v}")))
        .collect();
    let mut lines = Vec::new();
    for loss in distinct(s, |c| c.loss) {
        let cells: Vec<&CellStats> = ranges
            .iter()
            .filter_map(|r| {
                s.cells
                    .iter()
                    .find(|c| c.latency == 0 && c.loss == loss && c.range == *r)
            })
            .collect();
        if cells.len() < 2 {
            continue;
        }
        let p = points(&cells, metric, |_, c| {
            ranges.iter().position(|r| *r == c.range).unwrap_or(0) as f64
        });
        lines.push((loss, p));
    }
    let all: Vec<_> = lines.iter().flat_map(|l| l.1.iter().copied()).collect();
    let n = ranges.len().max(1) as f64;
    let (title, y_desc) = match metric {
        Metric::EtaT => (
            "E6: eta_t against the range of messages (latency 0)",
            "mean eta_t (95%)",
        ),
        Metric::Gathered => ("tasks gathered against the range", "mean gathered (95%)"),
    };
    let mut b = ChartBuilder::on(root);
    b.caption(title, super::label_font())
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(80);
    let mut c = b.build_cartesian_2d(-0.3..n - 0.7, y_range(&all))?;
    c.configure_mesh()
        .x_labels(ranges.len())
        .x_label_formatter(&|x| label_of(&names, *x))
        .x_desc("range (tiles, Euclidean, between the two agents)")
        .y_desc(y_desc)
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .draw()?;
    for (i, (loss, p)) in lines.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        c.draw_series(LineSeries::new(
            p.iter().map(|q| (q.0, q.1)),
            color.stroke_width(3),
        ))?
        .label(format!("loss {loss}"))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], color.stroke_width(3)));
        c.draw_series(p.iter().flat_map(|q| whisker(q.0, q.2, q.3, 0.04, color)))?;
        c.draw_series(p.iter().map(|q| Circle::new((q.0, q.1), 4, color.filled())))?;
    }
    super::legend(&mut c, SeriesLabelPosition::UpperRight)?;
    Ok(())
}
