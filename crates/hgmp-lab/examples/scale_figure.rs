//! The figure of BENCHMARKS.md's "500 agent processes" (issue 14): ticks per second against the
//! number of agent processes, multi-process before and after and in-process, log-log.
//!
//! `cargo run -p hgmp-lab --example scale_figure -- TABLE OUT_DIR`: TABLE has one line per team
//! size, `agents before_ms_per_tick after_ms_per_tick inproc_ms_per_tick` (`-` for none, `#`
//! comments); writes OUT_DIR/scale.png and scale.svg.

use hgmp_lab::figures::{Drawn, Figure, PALETTE, chart, label_font, render, tick_font};
use plotters::coord::Shift;
use plotters::prelude::*;

struct Scale {
    /// (agents, [ms per tick of each series]).
    rows: Vec<(f64, [Option<f64>; 3])>,
}

const SERIES: [&str; 3] = [
    "multi-process, before",
    "multi-process, after",
    "in-process (one process)",
];

impl Figure for Scale {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let tps = |ms: f64| 1000.0 / ms;
        let all: Vec<f64> = self
            .rows
            .iter()
            .flat_map(|(_, s)| s.iter().flatten().map(|&m| tps(m)))
            .collect();
        let hi = all.iter().cloned().fold(1.0, f64::max) * 2.0;
        let lo = all.iter().cloned().fold(hi, f64::min) / 2.0;
        let xmax = self.rows.iter().map(|r| r.0).fold(1.0, f64::max) * 1.5;
        let mut c = chart(root, "Ticks per second against agent processes (2 cores)")
            .build_cartesian_2d((4.0..xmax).log_scale(), (lo..hi).log_scale())?;
        c.configure_mesh()
            .x_desc("agent processes")
            .y_desc("ticks per second")
            .axis_desc_style(label_font())
            .label_style(tick_font())
            .draw()?;
        for (k, name) in SERIES.iter().enumerate() {
            let colour = PALETTE[k];
            let pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter_map(|(n, s)| s[k].map(|m| (*n, tps(m))))
                .collect();
            c.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(3)))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
                });
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 5, colour.filled())))?;
        }
        let goal = vec![(4.0, 50.0), (xmax, 50.0)];
        c.draw_series(LineSeries::new(goal, BLACK.mix(0.5).stroke_width(1)))?
            .label("goal at 500 agents: 50 ticks/s")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
        c.configure_series_labels()
            .label_font(tick_font())
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [table, out] = args.as_slice() else {
        return Err("usage: scale_figure TABLE OUT_DIR".into());
    };
    let mut rows = Vec::new();
    for line in std::fs::read_to_string(table)?.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.is_empty() || f[0].starts_with('#') {
            continue;
        }
        let v = |i: usize| f.get(i).and_then(|s| s.parse::<f64>().ok());
        rows.push((f[0].parse()?, [v(1), v(2), v(3)]));
    }
    for (name, bytes) in render("scale", &Scale { rows })? {
        std::fs::write(std::path::Path::new(out).join(name), bytes)?;
    }
    Ok(())
}
