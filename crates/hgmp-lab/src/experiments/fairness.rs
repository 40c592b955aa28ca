//! E1 (the paper's Fig. 6): is the work shared fairly? One-way ANOVA over the hunters' eta, a
//! paired t-test over two gatherers' eta (ANOVA for more than two), and each agent's box plot.

use hgmp_model::messages::Role;
use serde::Serialize;

use crate::error::LabError;
use crate::experiments::ALPHA;
use crate::stats::{self, Alternative, Anova, Computed, Describe, TTest};
use crate::table::Table;

/// One agent's eta over the missions.
#[derive(Debug, Serialize)]
pub struct AgentEta {
    /// `hunter0`, `gatherer1`, ...
    pub agent: String,
    pub eta: Describe,
}

/// E1's statistics.
#[derive(Debug, Serialize)]
pub struct Stats {
    pub missions: usize,
    pub eta_t: Describe,
    pub hunters: Vec<AgentEta>,
    pub gatherers: Vec<AgentEta>,
    /// H0: every hunter has the same mean eta.
    pub hunters_anova: Computed<Anova>,
    /// With exactly two gatherers, H0: mean(eta of gatherer 0 - eta of gatherer 1) = 0.
    pub gatherers_t_test: Computed<TTest>,
    /// With more than two gatherers, H0: every gatherer has the same mean eta.
    pub gatherers_anova: Computed<Anova>,
    /// Infinite etas (tasks at zero cost) left out of the tests: hunters' values, and gatherers'
    /// values (ANOVA) or pairs (t-test).
    pub hunters_non_finite: usize,
    pub gatherers_non_finite: usize,
}

/// The gatherers' fairness tests and how many values they left out.
pub struct GathererTests {
    pub t_test: Computed<TTest>,
    pub anova: Computed<Anova>,
    pub non_finite: usize,
}

/// ANOVA over the finite values of each group; the number of values left out.
fn anova_finite(etas: &[(String, Vec<f64>)]) -> (Computed<Anova>, usize) {
    let (groups, left): (Vec<Vec<f64>>, Vec<usize>) =
        etas.iter().map(|e| stats::finite(&e.1)).unzip();
    (
        stats::one_way_anova(&groups, ALPHA).into(),
        left.iter().sum(),
    )
}

/// The eta of each agent of `role` over `rows`, by id.
pub fn etas(
    table: &Table,
    role: Role,
    rows: &[usize],
) -> Result<Vec<(String, Vec<f64>)>, LabError> {
    table
        .agent_ids(role)
        .into_iter()
        .map(|id| {
            let agent = format!("{}{id}", role.name());
            let eta = table.f64s(&format!("{agent}_eta"), rows)?;
            Ok((agent, eta))
        })
        .collect()
}

fn described(etas: &[(String, Vec<f64>)]) -> Vec<AgentEta> {
    etas.iter()
        .map(|(agent, v)| AgentEta {
            agent: agent.clone(),
            eta: stats::describe(v),
        })
        .collect()
}

/// The fairness tests among the gatherers: the paired t-test (two) and ANOVA (more than two),
/// over finite values only.
pub fn gatherer_tests(etas: &[(String, Vec<f64>)]) -> GathererTests {
    let n = etas.len();
    let mut non_finite = 0;
    let t_test = if n == 2 {
        let (x, y, left) = stats::finite_pairs(&etas[0].1, &etas[1].1);
        non_finite = left;
        stats::paired_t_test(&x, &y, 0.0, Alternative::TwoSided, ALPHA).into()
    } else {
        Computed::unavailable(format!(
            "the paired t-test needs exactly 2 gatherers, this mission has {n}"
        ))
    };
    let anova = if n > 2 {
        let (anova, left) = anova_finite(etas);
        non_finite = left;
        anova
    } else {
        Computed::unavailable(format!(
            "ANOVA over gatherers is for more than 2 gatherers, this mission has {n}"
        ))
    };
    GathererTests {
        t_test,
        anova,
        non_finite,
    }
}

/// E1's statistics from its per-mission table (one cell).
pub fn summarize(table: &Table) -> Result<Stats, LabError> {
    let rows: Vec<usize> = (0..table.rows.len()).collect();
    let hunters = etas(table, Role::Hunter, &rows)?;
    let gatherers = etas(table, Role::Gatherer, &rows)?;
    let (hunters_anova, hunters_non_finite) = anova_finite(&hunters);
    let g = gatherer_tests(&gatherers);
    Ok(Stats {
        missions: rows.len(),
        eta_t: stats::describe(&table.f64s("eta_t", &rows)?),
        hunters: described(&hunters),
        gatherers: described(&gatherers),
        hunters_anova,
        gatherers_t_test: g.t_test,
        gatherers_anova: g.anova,
        hunters_non_finite,
        gatherers_non_finite: g.non_finite,
    })
}
