//! E2 and E3 (the paper's Figs. 7 and 8): eta_t over a grid of one role's margins (alpha, beta),
//! the mean per cell, the best cell and a least-squares polynomial surface fitted to the means.

use serde::Serialize;

use crate::error::LabError;
use crate::experiments::{Cell, cells_of};
use crate::fit::{self, SurfaceFit};
use crate::stats::{self, Computed};
use crate::table::Table;

/// A sweep of two config keys over {0, hi/steps, ..., hi} each.
pub struct Sweep {
    pub x: &'static str,
    pub y: &'static str,
    pub hi: f64,
    pub steps: u32,
}

/// E2: alpha_g, beta_g in {0, 0.025, ..., 0.5}.
pub const GATHERER: Sweep = Sweep {
    x: "gatherer.alpha",
    y: "gatherer.beta",
    hi: 0.5,
    steps: 20,
};

/// E3: alpha_h, beta_h in {0, 0.05, ..., 1}.
pub const HUNTER: Sweep = Sweep {
    x: "hunter.alpha",
    y: "hunter.beta",
    hi: 1.0,
    steps: 20,
};

/// The mean eta_t of one cell.
#[derive(Clone, Debug, Serialize)]
pub struct CellMean {
    pub x: f64,
    pub y: f64,
    pub missions: usize,
    pub mean_eta_t: f64,
    pub sd_eta_t: f64,
}

/// E2's or E3's statistics.
#[derive(Debug, Serialize)]
pub struct Stats {
    /// The config key along x (alpha) and y (beta).
    pub x: &'static str,
    pub y: &'static str,
    /// Every cell, x major.
    pub cells: Vec<CellMean>,
    /// The cell of the highest mean eta_t (the first of equals).
    pub best: Option<CellMean>,
    /// The surface fitted to the cells' mean eta_t.
    pub fit: Computed<SurfaceFit>,
}

impl Sweep {
    /// The value of step `i`: i hi / steps, rounded once.
    fn value(&self, i: u32) -> f64 {
        i as f64 * self.hi / self.steps as f64
    }

    /// The (steps + 1)^2 cells, x major.
    pub fn cells(&self) -> Vec<Cell> {
        let mut cells = Vec::new();
        for i in 0..=self.steps {
            for j in 0..=self.steps {
                cells.push(Cell {
                    settings: vec![
                        (self.x.to_owned(), format!("{:?}", self.value(i))),
                        (self.y.to_owned(), format!("{:?}", self.value(j))),
                    ],
                    ..Cell::default()
                });
            }
        }
        cells
    }

    /// The statistics from the per-mission table.
    pub fn summarize(&self, table: &Table, degree: u32) -> Result<Stats, LabError> {
        let mut cells = Vec::new();
        for (_, rows) in cells_of(table)? {
            let eta = table.f64s("eta_t", &rows)?;
            let d = stats::describe(&eta);
            cells.push(CellMean {
                x: table.f64s(self.x, &rows[..1])?[0],
                y: table.f64s(self.y, &rows[..1])?[0],
                missions: rows.len(),
                mean_eta_t: d.mean,
                sd_eta_t: d.sd,
            });
        }
        let best = cells
            .iter()
            .filter(|c| !c.mean_eta_t.is_nan())
            .fold(None::<&CellMean>, |b, c| match b {
                Some(b) if b.mean_eta_t >= c.mean_eta_t => Some(b),
                _ => Some(c),
            })
            .cloned();
        let points: Vec<(f64, f64, f64)> = cells.iter().map(|c| (c.x, c.y, c.mean_eta_t)).collect();
        Ok(Stats {
            x: self.x,
            y: self.y,
            fit: fit::fit_surface(&points, degree).into(),
            cells,
            best,
        })
    }
}
