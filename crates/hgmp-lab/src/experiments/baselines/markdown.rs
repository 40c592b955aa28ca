//! `baselines.md`: the statistics of a whole run as tables for people, one per map and fault
//! schedule: each cell's means, and each allocator's paired difference in eta_t from the paper's
//! scheme with its interval and p value.

use std::fmt::Write;

use super::summary::{Mean, Paired, Stats};
use crate::stats::Computed;

fn mean(m: &Mean, digits: usize) -> String {
    if !m.mean.is_finite() {
        return "-".into();
    }
    match m.ci.value() {
        Some(ci) => format!(
            "{:.digits$} [{:.digits$}, {:.digits$}]",
            m.mean, ci.low, ci.high
        ),
        None => format!("{:.digits$}", m.mean),
    }
}

fn difference(p: Option<&Paired>) -> String {
    let Some(p) = p else {
        return "(reference)".into();
    };
    let ci = match &p.difference_ci {
        Computed::Value(ci) => format!(" [{:+.5}, {:+.5}]", ci.low, ci.high),
        Computed::Unavailable { .. } => String::new(),
    };
    let pv = p
        .t_test
        .value()
        .map_or("-".into(), |t| format!("{:.2e}", t.p));
    format!("{:+.5}{ci} | {pv} | {}", p.mean_difference, p.verdict)
}

/// The tables of `s`; `seeds` as the settings give them.
pub fn markdown(s: &Stats, seeds: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Baselines: every allocator against `{}`\n\nSeeds {seeds} in every cell; means with \
         95% Student-t intervals; the difference is allocator - {} on the same seeds, with its \
         95% t interval and the two-sided paired t-test's p (`better`/`worse`: p < 0.05).\n",
        s.reference, s.reference
    );
    let mut settings: Vec<(&str, &str)> = Vec::new();
    for c in &s.cells {
        let k = (c.labels.map.as_str(), c.labels.faults.as_str());
        if !settings.contains(&k) {
            settings.push(k);
        }
    }
    for (map, faults) in settings {
        let _ = writeln!(out, "## Map `{map}`, faults `{faults}`\n");
        out.push_str(
            "| network | allocator | eta_t | gathered | C_t | messages / task | detection to \
             gathering (ticks) | eta_t difference | p | verdict |\n|---|---|---|---|---|---|---|\
             ---|---|---|\n",
        );
        for c in s
            .cells
            .iter()
            .filter(|c| c.labels.map == map && c.labels.faults == faults)
        {
            let l = &c.labels;
            let p = s.paired.iter().find(|p| {
                p.metric == "eta_t"
                    && (&p.allocator, &p.map, &p.faults, &p.network)
                        == (&l.allocator, &l.map, &l.faults, &l.network)
            });
            let eta = Mean {
                mean: c.eta_t.mean,
                ci: c.eta_t_ci.clone(),
                non_finite: c.eta_t.non_finite,
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                l.network,
                l.allocator,
                mean(&eta, 5),
                mean(&c.gathered, 1),
                mean(&c.cost_total, 0),
                mean(&c.messages_per_gathered, 1),
                mean(&c.detect_to_gather, 1),
                difference(p),
            );
        }
        out.push('\n');
    }
    out
}
