//! E7's per-mission table and its statistics: each cell's means with 95% Student-t intervals,
//! and each faulted cell paired with the cell without faults on the same seeds (the mean
//! difference, its interval and a paired t-test, as E8 pairs the allocators).

use serde::Serialize;

use super::{BACKOFF, Setting, sweep::Run};
use crate::error::LabError;
use crate::paired::{self, Sample};
use crate::stats::{self, Computed, Interval, TTest};
use crate::table::{Table, num};

/// One cell's statistics.
#[derive(Debug, Serialize)]
pub struct CellStats {
    #[serde(flatten)]
    pub setting: Setting,
    pub missions: usize,
    pub eta_t: f64,
    pub eta_t_ci: Computed<Interval>,
    /// Mean eta_t over the no-fault cell's.
    pub eta_t_relative: f64,
    pub gathered: f64,
    pub gathered_ci: Computed<Interval>,
    pub gathered_relative: f64,
    /// Means per mission: kills carried out, agents back, tasks a rejoined gatherer got back.
    pub kills: f64,
    pub recovered: f64,
    pub tasks_recovered: f64,
    /// Totals over the cell's missions: must all be 0.
    pub tasks_lost: u64,
    pub tasks_duplicated: u64,
    pub invariant_breaks: u64,
}

/// A faulted cell against the cell without faults on one metric, seed by seed.
#[derive(Debug, Serialize)]
pub struct Paired {
    pub cell: usize,
    #[serde(flatten)]
    pub setting: Setting,
    pub metric: &'static str,
    /// Pairs (seeds) used, and left out for a value that is not finite.
    pub n: usize,
    pub non_finite: usize,
    pub mean_no_faults: f64,
    pub mean_faulted: f64,
    /// Mean of faulted - no faults over the seeds, with its 95% t interval.
    pub mean_difference: f64,
    pub difference_ci: Computed<Interval>,
    /// The mean difference over the no-fault cell's mean.
    pub relative_difference: f64,
    /// Two-sided paired t-test at 0.05, H0: no difference.
    pub t_test: Computed<TTest>,
    /// `better`, `worse` (than without faults) or `no significant difference`.
    pub verdict: &'static str,
}

/// E7's statistics.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub backoff_ticks: u32,
    pub cells: Vec<CellStats>,
    /// Every faulted cell against the no-fault cell, on eta_t and on the tasks gathered.
    pub paired: Vec<Paired>,
    /// Over every mission: the tasks lost or counted twice and the ticks the invariant broke.
    pub tasks_lost: u64,
    pub tasks_duplicated: u64,
    pub invariant_breaks: u64,
}

/// The metrics paired with the no-fault cell (both: higher is better).
pub const METRICS: [&str; 2] = ["eta_t", "gathered"];

/// The columns of `faults.csv`.
pub const HEADER: [&str; 16] = [
    "cell",
    "seed",
    "role",
    "rate",
    "policy",
    "recovery_window",
    "eta_t",
    "gathered",
    "kills",
    "detected",
    "recovered",
    "tasks_recovered",
    "tasks_total",
    "tasks_lost",
    "tasks_duplicated",
    "invariant_breaks",
];

/// The per-mission table.
pub fn table(settings: &[Setting], runs: &[Run]) -> Table {
    let rows = runs
        .iter()
        .map(|r| {
            let s = &settings[r.cell];
            let f = &r.report.faults;
            let t = &r.report.tasks;
            let back: u32 = f.recoveries.iter().map(|x| x.tasks_recovered).sum();
            vec![
                r.cell.to_string(),
                r.seed.to_string(),
                s.role.map_or("none".into(), |r| r.name().to_owned()),
                num(s.rate),
                s.policy.name().to_owned(),
                s.window.to_string(),
                num(r.report.mission.eta_t),
                r.report.mission.gathered.to_string(),
                f.injected.to_string(),
                f.detected.to_string(),
                f.recovered.to_string(),
                back.to_string(),
                t.total.to_string(),
                t.lost.to_string(),
                t.duplicated.to_string(),
                t.invariant_breaks.to_string(),
            ]
        })
        .collect();
    Table {
        name: super::NAME.to_owned(),
        header: HEADER.iter().map(|h| h.to_string()).collect(),
        rows,
        keys: 2,
    }
}

fn mean(v: &[f64]) -> f64 {
    stats::describe(v).mean
}

/// A cell's seeds and values of the paired metrics, in table order.
struct Column {
    cell: usize,
    seeds: Vec<u64>,
    values: Vec<Vec<f64>>,
}

impl Column {
    fn sample(&self, m: usize) -> Sample<'_> {
        Sample {
            seeds: &self.seeds,
            values: &self.values[m],
        }
    }
}

/// E7's statistics from its per-mission table (of a whole run or of a shard).
pub fn summarize(settings: &[Setting], table: &Table) -> Result<Stats, LabError> {
    let mut cells = Vec::new();
    let mut columns = Vec::new();
    let mut base = (f64::NAN, f64::NAN);
    let seed = table.column("seed")?;
    for (cell, rows) in crate::experiments::cells_of(table)? {
        let setting = *settings.get(cell as usize).ok_or_else(|| LabError::Table {
            table: table.name.clone(),
            reason: format!("cell {cell}: E7 has cells 0..{}", settings.len()),
        })?;
        let col = |name: &str| table.f64s(name, &rows);
        let total =
            |name: &str| -> Result<u64, LabError> { Ok(col(name)?.iter().sum::<f64>() as u64) };
        let (eta, gathered) = (col("eta_t")?, col("gathered")?);
        if cell == 0 {
            base = (mean(&eta), mean(&gathered));
        }
        cells.push(CellStats {
            setting,
            missions: rows.len(),
            eta_t: mean(&eta),
            eta_t_ci: stats::mean_ci(&eta, 0.95).into(),
            eta_t_relative: mean(&eta) / base.0,
            gathered: mean(&gathered),
            gathered_ci: stats::mean_ci(&gathered, 0.95).into(),
            gathered_relative: mean(&gathered) / base.1,
            kills: mean(&col("kills")?),
            recovered: mean(&col("recovered")?),
            tasks_recovered: mean(&col("tasks_recovered")?),
            tasks_lost: total("tasks_lost")?,
            tasks_duplicated: total("tasks_duplicated")?,
            invariant_breaks: total("invariant_breaks")?,
        });
        columns.push(Column {
            cell: cell as usize,
            seeds: rows
                .iter()
                .map(|&r| table.u64_at(r, seed))
                .collect::<Result<_, _>>()?,
            values: vec![eta, gathered],
        });
    }
    Ok(Stats {
        backoff_ticks: BACKOFF,
        paired: pairs(settings, &columns),
        tasks_lost: cells.iter().map(|c| c.tasks_lost).sum(),
        tasks_duplicated: cells.iter().map(|c| c.tasks_duplicated).sum(),
        invariant_breaks: cells.iter().map(|c| c.invariant_breaks).sum(),
        cells,
    })
}

/// Every faulted cell against cell 0 (none if cell 0 is not in the table).
fn pairs(settings: &[Setting], columns: &[Column]) -> Vec<Paired> {
    let Some(reference) = columns.iter().find(|c| c.cell == 0) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for c in columns.iter().filter(|c| c.cell != 0) {
        for (m, metric) in METRICS.iter().enumerate() {
            let p = paired::compare(reference.sample(m), c.sample(m), true);
            out.push(Paired {
                cell: c.cell,
                setting: settings[c.cell],
                metric,
                n: p.n,
                non_finite: p.non_finite,
                mean_no_faults: p.mean_reference,
                mean_faulted: p.mean_other,
                mean_difference: p.mean_difference,
                difference_ci: p.difference_ci,
                relative_difference: p.mean_difference / p.mean_reference,
                t_test: p.t_test,
                verdict: p.verdict,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(cell: usize, seed: u64, eta: f64, gathered: u32) -> Vec<String> {
        let s = &super::super::settings()[cell];
        let mut r = vec![
            cell.to_string(),
            seed.to_string(),
            s.role.map_or("none".into(), |r| r.name().to_owned()),
            num(s.rate),
            s.policy.name().to_owned(),
            s.window.to_string(),
            num(eta),
            gathered.to_string(),
        ];
        r.extend(std::iter::repeat_n("0".to_string(), HEADER.len() - r.len()));
        r
    }

    #[test]
    fn a_faulted_cell_is_paired_with_the_no_fault_cell_seed_by_seed() {
        let settings = super::super::settings();
        // Cell 1 gathers 5 fewer tasks on every seed, and an eta_t that moves both ways.
        let mut rows = Vec::new();
        for seed in 0..4 {
            rows.push(row(
                0,
                seed,
                0.04 + seed as f64 * 0.01,
                30 + seed as u32 * 7,
            ));
        }
        for (seed, eta) in [0.05, 0.04, 0.07, 0.06].into_iter().enumerate() {
            rows.push(row(
                1,
                seed as u64,
                eta,
                25 + seed as u32 * 7 + (seed % 2) as u32,
            ));
        }
        let t = Table {
            name: "faults".into(),
            header: HEADER.iter().map(|h| h.to_string()).collect(),
            rows,
            keys: 2,
        };
        let s = summarize(&settings, &t).unwrap();
        assert_eq!(s.paired.len(), 2);
        let g = s.paired.iter().find(|p| p.metric == "gathered").unwrap();
        assert_eq!((g.cell, g.n, g.verdict), (1, 4, "worse"));
        assert!((g.mean_difference + 4.5).abs() < 1e-12, "{g:?}");
        assert!((g.relative_difference - g.mean_difference / g.mean_no_faults).abs() < 1e-15);
        let e = s.paired.iter().find(|p| p.metric == "eta_t").unwrap();
        assert_eq!(e.verdict, "no significant difference");
        // A cell the grid does not have is an error, not a panic.
        let mut bad = t.clone();
        bad.rows[7][0] = "99".into();
        assert!(summarize(&settings, &bad).is_err());
    }
}
