//! The statistics of `baselines`: each cell's means with their 95% Student-t intervals, and each
//! allocator's paired comparison with the paper's scheme on the same seeds (`paired.rs`): the
//! mean of the differences with its t interval and a two-sided paired t-test.

use serde::Serialize;

use super::{Choice, Labels, REFERENCE};
use crate::error::LabError;
use crate::experiments::cells_of;
use crate::paired::{self, Sample};
use crate::stats::{self, Computed, Describe, Interval, TTest};
use crate::table::Table;

/// The metrics compared: (name in the summary, whether higher is better).
pub const METRICS: [(&str, bool); 5] = [
    ("eta_t", true),
    ("gathered", true),
    ("cost_total", false),
    ("messages_per_gathered", false),
    ("detect_to_gather", false),
];

/// A mean over the finite values with its 95% interval.
#[derive(Debug, Serialize)]
pub struct Mean {
    pub mean: f64,
    pub ci: Computed<Interval>,
    /// Values left out (not finite: e.g. messages per task of a mission that gathered none).
    pub non_finite: usize,
}

impl Mean {
    fn of(v: &[f64]) -> Mean {
        let (kept, non_finite) = stats::finite(v);
        Mean {
            mean: stats::describe(&kept).mean,
            ci: stats::mean_ci(&kept, 0.95).into(),
            non_finite,
        }
    }
}

/// One cell's missions.
#[derive(Debug, Serialize)]
pub struct CellStats {
    #[serde(flatten)]
    pub labels: Labels,
    pub missions: usize,
    pub eta_t: Describe,
    pub eta_t_ci: Computed<Interval>,
    pub gathered: Mean,
    /// C_t (eq. 14).
    pub cost_total: Mean,
    /// Negotiation messages sent (every kind, SPEC section 12, gatherer-to-gatherer ones too)
    /// per task gathered.
    pub messages_per_gathered: Mean,
    /// Each mission's mean ticks from a task's detection to its gathering, averaged; and from
    /// its spawn. Unavailable where the runtime could not watch the world (`--transport ipc`).
    pub detect_to_gather: Mean,
    pub spawn_to_gather: Mean,
}

/// One allocator against the paper's scheme on one metric of one setting.
#[derive(Debug, Serialize)]
pub struct Paired {
    pub map: String,
    pub faults: String,
    pub network: String,
    pub allocator: String,
    pub metric: &'static str,
    /// Pairs (seeds) used, and left out for a value that is not finite.
    pub n: usize,
    pub non_finite: usize,
    pub mean_reference: f64,
    pub mean_allocator: f64,
    /// Mean of allocator - hunter-gatherer over the seeds, with its 95% t interval.
    pub mean_difference: f64,
    pub difference_ci: Computed<Interval>,
    /// Two-sided paired t-test, H0: no difference.
    pub t_test: Computed<TTest>,
    /// `better`, `worse` (than the paper's scheme, at ALPHA) or `no significant difference`.
    pub verdict: &'static str,
}

/// The statistics of `baselines`.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub reference: &'static str,
    pub cells: Vec<CellStats>,
    pub paired: Vec<Paired>,
}

/// A cell's metric per mission, in seed order.
struct Column {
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

fn columns(table: &Table, rows: &[usize]) -> Result<Column, LabError> {
    let seed = table.column("seed")?;
    let eta = table.f64s("eta_t", rows)?;
    let gathered = table.f64s("gathered", rows)?;
    let cost = table.f64s("cost_total", rows)?;
    let sent = table.f64s("messages_sent", rows)?;
    let per_task: Vec<f64> = sent.iter().zip(&gathered).map(|(s, g)| s / g).collect();
    // Empty where the runtime did not watch the mission: not a number, so left out.
    let optional = |name: &str| -> Result<Vec<f64>, LabError> {
        let Ok(col) = table.column(name) else {
            return Ok(vec![f64::NAN; rows.len()]);
        };
        rows.iter()
            .map(|&r| match table.rows[r][col].as_str() {
                "" => Ok(f64::NAN),
                _ => table.f64_at(r, col),
            })
            .collect()
    };
    Ok(Column {
        seeds: rows
            .iter()
            .map(|&r| table.u64_at(r, seed))
            .collect::<Result<_, _>>()?,
        values: vec![
            eta,
            gathered,
            cost,
            per_task,
            optional("detect_to_gather_mean")?,
            optional("spawn_to_gather_mean")?,
        ],
    })
}

/// The statistics from the per-mission table of a run of `choice`.
pub fn summarize(table: &Table, choice: &Choice) -> Result<Stats, LabError> {
    let labels = choice.cells();
    let mut cells = Vec::new();
    let mut data = Vec::new();
    for (index, rows) in cells_of(table)? {
        let (l, _) = labels.get(index as usize).ok_or_else(|| LabError::Table {
            table: table.name.clone(),
            reason: format!("cell {index} is not a cell of this run's choice of levels"),
        })?;
        let c = columns(table, &rows)?;
        let v = &c.values;
        cells.push(CellStats {
            labels: l.clone(),
            missions: rows.len(),
            eta_t: stats::describe(&v[0]),
            eta_t_ci: stats::mean_ci(&v[0], 0.95).into(),
            gathered: Mean::of(&v[1]),
            cost_total: Mean::of(&v[2]),
            messages_per_gathered: Mean::of(&v[3]),
            detect_to_gather: Mean::of(&v[4]),
            spawn_to_gather: Mean::of(&v[5]),
        });
        data.push((l, c));
    }
    let mut paired = Vec::new();
    for (l, c) in &data {
        if l.allocator == REFERENCE {
            continue;
        }
        let same = |r: &&(&Labels, Column)| {
            r.0.allocator == REFERENCE
                && (&r.0.map, &r.0.faults, &r.0.network) == (&l.map, &l.faults, &l.network)
        };
        let Some((_, reference)) = data.iter().find(same) else {
            continue;
        };
        for (m, (metric, higher_is_better)) in super::summary::METRICS.iter().enumerate() {
            paired.push(pair(l, metric, *higher_is_better, reference, c, m));
        }
    }
    Ok(Stats {
        reference: REFERENCE,
        cells,
        paired,
    })
}

fn pair(
    l: &Labels,
    metric: &'static str,
    higher_is_better: bool,
    reference: &Column,
    other: &Column,
    m: usize,
) -> Paired {
    let c = paired::compare(reference.sample(m), other.sample(m), higher_is_better);
    Paired {
        map: l.map.clone(),
        faults: l.faults.clone(),
        network: l.network.clone(),
        allocator: l.allocator.clone(),
        metric,
        n: c.n,
        non_finite: c.non_finite,
        mean_reference: c.mean_reference,
        mean_allocator: c.mean_other,
        mean_difference: c.mean_difference,
        difference_ci: c.difference_ci,
        t_test: c.t_test,
        verdict: c.verdict,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column(seeds: &[u64], eta: &[f64]) -> Column {
        Column {
            seeds: seeds.to_vec(),
            values: vec![eta.to_vec(); 6],
        }
    }

    fn labels() -> Labels {
        Labels {
            allocator: "greedy".into(),
            map: "paper".into(),
            faults: "none".into(),
            network: "perfect".into(),
        }
    }

    #[test]
    fn a_clear_gain_is_better_and_its_interval_excludes_zero() {
        let seeds = [0, 1, 2, 3, 4];
        let hg = column(&seeds, &[1.0, 2.0, 3.0, 4.0, 5.0]);
        let other = column(&seeds, &[1.5, 2.4, 3.6, 4.5, 5.4]);
        let p = pair(&labels(), "eta_t", true, &hg, &other, 0);
        assert_eq!(p.n, 5);
        assert!((p.mean_difference - 0.48).abs() < 1e-12, "{p:?}");
        let ci = p.difference_ci.value().unwrap();
        assert!(ci.low > 0.0 && ci.high > ci.low, "{ci:?}");
        assert_eq!(p.verdict, "better");
        // Lower is better for a cost: the same gain is worse.
        let p = pair(&labels(), "cost_total", false, &hg, &other, 2);
        assert_eq!(p.verdict, "worse");
        // Noise around zero: no difference.
        let noisy = column(&seeds, &[1.1, 1.9, 3.1, 3.9, 5.0]);
        let p = pair(&labels(), "eta_t", true, &hg, &noisy, 0);
        assert_eq!(p.verdict, "no significant difference");
    }

    #[test]
    fn other_seeds_or_missing_values_are_not_paired() {
        let hg = column(&[0, 1, 2], &[1.0, 2.0, 3.0]);
        let other = column(&[3, 4, 5], &[1.0, 2.0, 3.0]);
        let p = pair(&labels(), "eta_t", true, &hg, &other, 0);
        assert!(p.t_test.value().is_none());
        assert_eq!(p.verdict, "no significant difference");
        let gaps = column(&[0, 1, 2], &[f64::NAN, 2.5, 3.1]);
        let p = pair(&labels(), "eta_t", true, &hg, &gaps, 0);
        assert_eq!((p.n, p.non_finite), (2, 1));
    }
}
