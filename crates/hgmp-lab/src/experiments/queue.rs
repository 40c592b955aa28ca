//! E4 (the paper's Figs. 9-11): eta_t for q_max = 1..10, the one-sided paired t-test of
//! q_max = 10 against q_max = 1 with the improvement D0 = d0 mu_1, the gatherers' fairness per
//! q_max, and the mean eta_t(tau) for q_max in {1, 4, 10} (table `queue-convergence`).

use hgmp_model::messages::Role;
use hgmp_model::metrics::Report;
use serde::Serialize;

use crate::error::LabError;
use crate::experiments::{ALPHA, Cell, cells_of, fairness};
use crate::stats::{self, Alternative, Anova, Computed, Describe, TTest};
use crate::table::{Table, num};

/// The queue sizes of the sweep.
pub const QUEUES: std::ops::RangeInclusive<u32> = 1..=10;
/// The queue sizes of the convergence curves.
pub const CURVES: [u32; 3] = [1, 4, 10];
/// The convergence table records eta_t every this many ticks (and at the last tick).
pub const STRIDE: u32 = 10;
/// The name of the convergence table.
pub const CONVERGENCE: &str = "queue-convergence";
const KEY: &str = "gatherer.queue";

pub fn cells() -> Vec<Cell> {
    QUEUES
        .map(|q| Cell {
            settings: vec![(KEY.to_owned(), q.to_string())],
            ..Cell::default()
        })
        .collect()
}

/// eta_t of each mission of the curves' queue sizes at ticks STRIDE, 2 STRIDE, ... and the last.
pub fn convergence_table(cells: &[Cell], reports: &[(usize, u64, &Report)]) -> Table {
    let mut rows = Vec::new();
    for &(cell, seed, report) in reports {
        let q = &cells[cell].settings[0].1;
        if !CURVES.iter().any(|c| c.to_string() == *q) {
            continue;
        }
        let series = &report.mission.eta_t_per_tick;
        for (i, eta) in series.iter().enumerate() {
            let tick = i as u32 + 1;
            if tick.is_multiple_of(STRIDE) || i + 1 == series.len() {
                rows.push(vec![
                    cell.to_string(),
                    seed.to_string(),
                    tick.to_string(),
                    q.clone(),
                    num(*eta),
                ]);
            }
        }
    }
    Table {
        name: CONVERGENCE.to_owned(),
        header: ["cell", "seed", "tick", KEY, "eta_t"]
            .map(String::from)
            .to_vec(),
        rows,
        keys: 3,
    }
}

/// One queue size.
#[derive(Debug, Serialize)]
pub struct QueueCell {
    pub q_max: u32,
    pub eta_t: Describe,
    pub gatherers_t_test: Computed<TTest>,
    pub gatherers_anova: Computed<Anova>,
    /// Infinite gatherer etas left out of the fairness tests.
    pub gatherers_non_finite: usize,
}

/// The test of q_max = 10 against q_max = 1.
#[derive(Debug, Serialize)]
pub struct Improvement {
    pub q_low: u32,
    pub q_high: u32,
    /// `--d0`: D0 = d0_fraction mu_low.
    pub d0_fraction: f64,
    /// mean eta_t at q_low (mu_1), over the pairs of finite eta_t that the test uses.
    pub mu_low: f64,
    /// H0: mean(eta_t(q_high) - eta_t(q_low)) <= D0, paired by seed.
    pub test: Computed<TTest>,
}

/// The mean eta_t(tau) of one queue size.
#[derive(Debug, Serialize)]
pub struct Curve {
    pub q_max: u32,
    pub ticks: Vec<u32>,
    pub mean_eta_t: Vec<f64>,
}

/// E4's statistics.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub per_queue: Vec<QueueCell>,
    pub improvement: Improvement,
    pub convergence: Vec<Curve>,
}

/// E4's statistics from its two tables.
pub fn summarize(table: &Table, convergence: &Table, d0: f64) -> Result<Stats, LabError> {
    let mut per_queue = Vec::new();
    // (q, seeds, eta_t) per cell, for the paired test.
    let mut by_queue: Vec<(u32, Vec<u64>, Vec<f64>)> = Vec::new();
    let seed = table.column("seed")?;
    for (_, rows) in cells_of(table)? {
        let q = table.f64s(KEY, &rows[..1])?[0] as u32;
        let eta = table.f64s("eta_t", &rows)?;
        let g = fairness::gatherer_tests(&fairness::etas(table, Role::Gatherer, &rows)?);
        per_queue.push(QueueCell {
            q_max: q,
            eta_t: stats::describe(&eta),
            gatherers_t_test: g.t_test,
            gatherers_anova: g.anova,
            gatherers_non_finite: g.non_finite,
        });
        let seeds = rows
            .iter()
            .map(|&r| table.u64_at(r, seed))
            .collect::<Result<_, _>>()?;
        by_queue.push((q, seeds, eta));
    }
    let (q_low, q_high) = (*QUEUES.start(), *QUEUES.end());
    let find = |q: u32| by_queue.iter().find(|c| c.0 == q);
    let (mu_low, test) = match (find(q_low), find(q_high)) {
        (Some(low), Some(high)) if low.1 == high.1 => {
            let (x, y, _) = stats::finite_pairs(&high.2, &low.2);
            let mu = stats::describe(&y).mean;
            let test = stats::paired_t_test(&x, &y, d0 * mu, Alternative::Greater, ALPHA).into();
            (mu, test)
        }
        (Some(_), Some(_)) => {
            return Err(LabError::Table {
                table: table.name.clone(),
                reason: format!("q_max {q_low} and {q_high} were run with different seeds"),
            });
        }
        _ => (
            f64::NAN,
            Computed::unavailable(format!("needs missions at q_max {q_low} and {q_high}")),
        ),
    };
    Ok(Stats {
        per_queue,
        improvement: Improvement {
            q_low,
            q_high,
            d0_fraction: d0,
            mu_low,
            test,
        },
        convergence: curves(convergence)?,
    })
}

/// The mean eta_t at each recorded tick, per queue size (missions in seed order).
fn curves(t: &Table) -> Result<Vec<Curve>, LabError> {
    let (qc, tc, ec) = (t.column(KEY)?, t.column("tick")?, t.column("eta_t")?);
    let mut out = Vec::new();
    for (_, rows) in cells_of(t)? {
        let q = t.u64_at(rows[0], qc)? as u32;
        // Ticks of the first mission; every mission of a cell has the same.
        let mut ticks: Vec<u32> = Vec::new();
        let mut sums: Vec<Vec<f64>> = Vec::new();
        for &r in &rows {
            let tick = t.u64_at(r, tc)? as u32;
            let at = match ticks.iter().position(|&k| k == tick) {
                Some(i) => i,
                None => {
                    ticks.push(tick);
                    sums.push(Vec::new());
                    ticks.len() - 1
                }
            };
            sums[at].push(t.f64_at(r, ec)?);
        }
        let mean_eta_t = sums.iter().map(|v| stats::describe(v).mean).collect();
        out.push(Curve {
            q_max: q,
            ticks,
            mean_eta_t,
        });
    }
    Ok(out)
}
