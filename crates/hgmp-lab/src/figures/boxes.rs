//! Box plots: Fig. 6 (eta per agent), Fig. 9 (eta_t per q_max), Fig. 10 (the gatherers' eta per
//! q_max). Boxes are the lab's quartiles (R type 8), whiskers the finite minimum and maximum.

use hgmp_model::messages::Role;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, PALETTE, chart, headroom, label_font, label_of, padded, tick_font};
use crate::error::LabError;
use crate::experiments::{cells_of, fairness, queue};
use crate::stats::{self, Describe};
use crate::table::Table;

/// One box at x (category index plus offset) of `width`.
struct BoxItem {
    x: f64,
    width: f64,
    d: Describe,
    color: RGBColor,
}

/// A box-plot chart: categories 0..n along x, boxes, legend entries (label, colour).
struct BoxChart {
    title: String,
    x_desc: String,
    y_desc: String,
    categories: Vec<String>,
    boxes: Vec<BoxItem>,
    legend: Vec<(String, RGBColor)>,
}

impl Figure for BoxChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let n = self.categories.len().max(1);
        let y = headroom(padded(self.boxes.iter().flat_map(|b| [b.d.min, b.d.max])));
        let mut c = chart(root, &self.title).build_cartesian_2d(-0.5..n as f64 - 0.5, y)?;
        let cats = &self.categories;
        let fmt = |x: &f64| label_of(cats, *x);
        c.configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&fmt)
            .x_desc(self.x_desc.as_str())
            .y_desc(self.y_desc.as_str())
            .label_style(tick_font())
            .axis_desc_style(label_font())
            .draw()?;
        for b in self.boxes.iter().filter(|b| b.d.n > 0) {
            let (l, r, m) = (b.x - b.width / 2.0, b.x + b.width / 2.0, b.x);
            let d = &b.d;
            let line = b.color.stroke_width(2);
            let cap = b.width / 4.0;
            c.draw_series([
                Rectangle::new([(l, d.q1), (r, d.q3)], b.color.mix(0.35).filled()),
                Rectangle::new([(l, d.q1), (r, d.q3)], line),
            ])?;
            c.draw_series(
                [
                    vec![(l, d.median), (r, d.median)],
                    vec![(m, d.q3), (m, d.max)],
                    vec![(m, d.q1), (m, d.min)],
                    vec![(m - cap, d.max), (m + cap, d.max)],
                    vec![(m - cap, d.min), (m + cap, d.min)],
                ]
                .into_iter()
                .map(|p| PathElement::new(p, line)),
            )?;
            c.draw_series([Circle::new((m, d.mean), 4, BLACK.filled())])?;
        }
        for (label, color) in &self.legend {
            let color = *color;
            c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], color.filled())
                });
        }
        c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("mean")
            .legend(|(x, y)| Circle::new((x + 9, y), 4, BLACK.filled()));
        super::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

/// Fig. 6: eta of every hunter and gatherer over E1's missions.
pub struct Fairness(BoxChart);

impl Fairness {
    pub fn new(s: &fairness::Stats) -> Self {
        let mut categories = Vec::new();
        let mut boxes = Vec::new();
        for (agents, color) in [(&s.hunters, PALETTE[0]), (&s.gatherers, PALETTE[1])] {
            for a in agents {
                boxes.push(BoxItem {
                    x: categories.len() as f64,
                    width: 0.6,
                    d: a.eta.clone(),
                    color,
                });
                categories.push(a.agent.clone());
            }
        }
        Fairness(BoxChart {
            title: format!("Fig. 6: fairness, eta per agent ({} missions)", s.missions),
            x_desc: "agent".into(),
            y_desc: "eta (tasks per unit cost)".into(),
            categories,
            boxes,
            legend: vec![
                ("hunters".into(), PALETTE[0]),
                ("gatherers".into(), PALETTE[1]),
            ],
        })
    }
}

impl Figure for Fairness {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        self.0.draw(root)
    }
}

/// Fig. 9: eta_t per q_max.
pub struct QueueEta(BoxChart);

impl QueueEta {
    pub fn new(s: &queue::Stats) -> Self {
        let categories = s.per_queue.iter().map(|q| q.q_max.to_string()).collect();
        let boxes = s
            .per_queue
            .iter()
            .enumerate()
            .map(|(i, q)| BoxItem {
                x: i as f64,
                width: 0.6,
                d: q.eta_t.clone(),
                color: PALETTE[2],
            })
            .collect();
        QueueEta(BoxChart {
            title: "Fig. 9: team effectiveness per queue size".into(),
            x_desc: "q_max (gatherer queue size)".into(),
            y_desc: "eta_t".into(),
            categories,
            boxes,
            legend: vec![("eta_t".into(), PALETTE[2])],
        })
    }
}

impl Figure for QueueEta {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        self.0.draw(root)
    }
}

/// Fig. 10: each gatherer's eta per q_max, side by side.
pub struct QueueFairness(BoxChart);

impl QueueFairness {
    pub fn new(table: &Table) -> Result<Self, LabError> {
        let mut categories = Vec::new();
        let mut boxes = Vec::new();
        let mut legend: Vec<(String, RGBColor)> = Vec::new();
        for (i, (_, rows)) in cells_of(table)?.into_iter().enumerate() {
            let q = table.f64s("gatherer.queue", &rows[..1])?[0];
            categories.push(format!("{q}"));
            let etas = fairness::etas(table, Role::Gatherer, &rows)?;
            let k = etas.len().max(1) as f64;
            let width = 0.8 / k;
            for (j, (agent, eta)) in etas.iter().enumerate() {
                let color = PALETTE[j % PALETTE.len()];
                if !legend.iter().any(|l| &l.0 == agent) {
                    legend.push((agent.clone(), color));
                }
                boxes.push(BoxItem {
                    x: i as f64 - 0.4 + width * (j as f64 + 0.5),
                    width: width * 0.85,
                    d: stats::describe(eta),
                    color,
                });
            }
        }
        Ok(QueueFairness(BoxChart {
            title: "Fig. 10: gatherers' eta per queue size".into(),
            x_desc: "q_max (gatherer queue size)".into(),
            y_desc: "eta (tasks per unit cost)".into(),
            categories,
            boxes,
            legend,
        }))
    }
}

impl Figure for QueueFairness {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        self.0.draw(root)
    }
}
