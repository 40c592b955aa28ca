//! E5 (the paper's Fig. 12): the scheme against the single-type baseline. rho only weighs the
//! recorded costs, so each mission is re-weighed for rho_h / rho_g in {0, 0.1, ..., 1}
//! (rho_g as configured) instead of run again; the crossing ratio is interpolated linearly.

use hgmp_model::messages::Role;
use hgmp_model::metrics::effectiveness;
use hgmp_model::params::Params;
use serde::Serialize;

use crate::error::LabError;
use crate::experiments::{Cell, cells_of};
use crate::table::Table;

/// The queue sizes of the scheme's curves.
pub const QUEUES: [u32; 3] = [1, 4, 10];
/// The ratios rho_h / rho_g: i / RATIO_STEPS for i in 0..=RATIO_STEPS.
pub const RATIO_STEPS: u32 = 10;

/// The ratios of the curves.
pub fn ratios() -> Vec<f64> {
    (0..=RATIO_STEPS)
        .map(|i| i as f64 / RATIO_STEPS as f64)
        .collect()
}

/// The scheme for each queue size, then the baseline with n_h + n_g and with n_g generalists.
pub fn cells(base: &Params) -> Vec<Cell> {
    let mut cells: Vec<Cell> = QUEUES
        .iter()
        .map(|q| Cell {
            settings: vec![
                ("scheme".into(), "hunter-gatherer".into()),
                ("gatherer.queue".into(), q.to_string()),
            ],
            ..Cell::default()
        })
        .collect();
    let mut teams = vec![base.hunters + base.gatherers, base.gatherers];
    teams.dedup();
    for n in teams.into_iter().filter(|&n| n > 0) {
        cells.push(Cell {
            settings: vec![
                ("scheme".into(), "single-type".into()),
                ("agents.generalists".into(), n.to_string()),
            ],
            ..Cell::default()
        });
    }
    cells
}

/// The scheme's mean eta_t at each ratio, for one queue size.
#[derive(Debug, Serialize)]
pub struct Curve {
    pub q_max: u32,
    pub missions: usize,
    pub mean_eta_t: Vec<f64>,
}

/// The baseline's mean eta_t (the same at every ratio).
#[derive(Debug, Serialize)]
pub struct Baseline {
    pub generalists: u32,
    pub missions: usize,
    pub mean_eta_t: f64,
}

/// Where a curve meets a baseline.
#[derive(Debug, Serialize)]
pub struct Crossing {
    pub q_max: u32,
    pub generalists: u32,
    /// The first ratio where the curve meets the baseline (linear between grid ratios).
    pub ratio: Option<f64>,
    /// `crosses`, `above at every ratio` or `below at every ratio`.
    pub note: String,
}

/// E5's statistics.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub rho_gatherer: f64,
    pub ratios: Vec<f64>,
    pub curves: Vec<Curve>,
    pub baselines: Vec<Baseline>,
    pub crossings: Vec<Crossing>,
}

/// The sum of the non-empty `{role}{id}_cost` cells of `row`.
pub fn role_cost(table: &Table, role: Role, row: usize) -> Result<f64, LabError> {
    let mut sum = 0.0;
    for id in table.agent_ids(role) {
        let col = table.column(&format!("{}{id}_cost", role.name()))?;
        if !table.rows[row][col].is_empty() {
            sum += table.f64_at(row, col)?;
        }
    }
    Ok(sum)
}

/// eta_t of mission `row` with the weights rho_h = ratio rho_g and rho_g (eq. 14 and 16).
pub fn reweighed(table: &Table, row: usize, ratio: f64, rho_g: f64) -> Result<f64, LabError> {
    let gamma = table.u64_at(row, table.column("gamma_t")?)? as u32;
    let hunters = role_cost(table, Role::Hunter, row)?;
    let others = role_cost(table, Role::Gatherer, row)? + role_cost(table, Role::Generalist, row)?;
    Ok(effectiveness(
        gamma,
        ratio * rho_g * hunters + rho_g * others,
    ))
}

fn mean(v: &[f64]) -> f64 {
    crate::stats::describe(v).mean
}

/// E5's statistics from its per-mission table.
pub fn summarize(table: &Table, rho_g: f64) -> Result<Stats, LabError> {
    let ratios = ratios();
    let (scheme, queue, team) = (
        table.column("scheme")?,
        table.column("gatherer.queue")?,
        table.column("agents.generalists")?,
    );
    let (mut curves, mut baselines) = (Vec::new(), Vec::new());
    for (_, rows) in cells_of(table)? {
        let first = rows[0];
        if table.rows[first][scheme] == "single-type" {
            let eta: Vec<f64> = rows
                .iter()
                .map(|&r| reweighed(table, r, 0.0, rho_g))
                .collect::<Result<_, _>>()?;
            baselines.push(Baseline {
                generalists: table.u64_at(first, team)? as u32,
                missions: rows.len(),
                mean_eta_t: mean(&eta),
            });
        } else {
            let mut mean_eta_t = Vec::new();
            for &ratio in &ratios {
                let eta: Vec<f64> = rows
                    .iter()
                    .map(|&r| reweighed(table, r, ratio, rho_g))
                    .collect::<Result<_, _>>()?;
                mean_eta_t.push(mean(&eta));
            }
            curves.push(Curve {
                q_max: table.u64_at(first, queue)? as u32,
                missions: rows.len(),
                mean_eta_t,
            });
        }
    }
    let mut crossings = Vec::new();
    for c in &curves {
        for b in &baselines {
            let (ratio, note) = crossing(&ratios, &c.mean_eta_t, b.mean_eta_t);
            crossings.push(Crossing {
                q_max: c.q_max,
                generalists: b.generalists,
                ratio,
                note: note.to_owned(),
            });
        }
    }
    Ok(Stats {
        rho_gatherer: rho_g,
        ratios,
        curves,
        baselines,
        crossings,
    })
}

/// The first x where the piecewise-linear curve (xs, ys) meets the level `at`.
pub fn crossing(xs: &[f64], ys: &[f64], at: f64) -> (Option<f64>, &'static str) {
    let d: Vec<f64> = ys.iter().map(|y| y - at).collect();
    for i in 0..d.len() {
        if d[i] == 0.0 {
            return (Some(xs[i]), "crosses");
        }
        if i + 1 < d.len() && d[i].signum() != d[i + 1].signum() && d[i + 1] != 0.0 {
            if !(d[i].is_finite() && d[i + 1].is_finite()) {
                continue;
            }
            let x = xs[i] + (xs[i + 1] - xs[i]) * d[i] / (d[i] - d[i + 1]);
            return (Some(x), "crosses");
        }
    }
    if d.iter().all(|v| *v > 0.0) {
        (None, "above at every ratio")
    } else if d.iter().all(|v| *v < 0.0) {
        (None, "below at every ratio")
    } else {
        (None, "undefined (not a number at some ratio)")
    }
}
