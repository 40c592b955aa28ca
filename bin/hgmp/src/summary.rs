//! The summary table printed after a mission.

use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use std::fmt::Write;

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "inf".into()
    }
}

/// Per-agent and mission tables, as text.
pub fn render(params: &Params, report: &Report) -> String {
    let mut agents = Table::new();
    agents.load_style(UTF8_FULL_CONDENSED);
    // Which agents were lost, and when, only when one was.
    let faulted = report
        .agents
        .iter()
        .any(|a| !a.alive || a.lost_at.is_some());
    let mut header = vec![
        "role",
        "id",
        "tasks",
        "cost",
        "distance",
        "eta",
        "incentive",
        "utility",
    ];
    if faulted {
        header.push("status");
    }
    agents.set_header(header);
    for a in &report.agents {
        let mut row = vec![
            a.role.name().to_string(),
            a.id.to_string(),
            a.tasks.to_string(),
            format!("{:.1}", a.cost),
            format!("{:.1}", a.distance),
            num(a.eta),
            format!("{:.1}", a.incentive),
            format!("{:.1}", a.utility),
        ];
        if faulted {
            row.push(agent_status(a));
        }
        agents.add_row(row);
    }
    let m = &report.mission;
    let mut mission = Table::new();
    mission.load_style(UTF8_FULL_CONDENSED);
    mission.set_header(["mission", "value"]);
    let mut rows: Vec<(&str, String)> = vec![
        ("scheme", m.scheme.clone()),
        ("seed", m.seed.to_string()),
        ("ticks", m.ticks.to_string()),
        ("gamma_t (tasks gathered)", m.gamma_t.to_string()),
        ("C_t (weighted cost)", format!("{:.2}", m.cost_total)),
        ("eta_t", num(m.eta_t)),
        ("agreements", m.agreements.to_string()),
        ("bargains", m.bargains.to_string()),
        ("auctions", m.auctions.to_string()),
        ("rejected offers", m.rejected_offers.to_string()),
        (
            "dropped tasks (unprofitable / patience)",
            format!(
                "{} ({} / {})",
                m.dropped_tasks, m.dropped_unprofitable, m.dropped_patience
            ),
        ),
        (
            "unattributed hunter distance",
            format!("{:.1}", m.unattributed_hunter_distance),
        ),
        (
            "board wait, mean / max ticks",
            format!("{:.2} / {}", m.board_wait_mean, m.board_wait_max),
        ),
        ("authors' score", format!("{:.3}", m.authors_score)),
    ];
    let f = &report.faults;
    if m.agents_lost > 0 || f.injected > 0 {
        let t = &report.tasks;
        rows.extend([
            (
                "faults injected / detected / recovered",
                format!("{} / {} / {}", f.injected, f.detected, f.recovered),
            ),
            (
                "agents lost / rejoined",
                format!("{} / {}", m.agents_lost, m.agents_rejoined),
            ),
            (
                "tasks returned / recovered",
                format!("{} / {}", m.tasks_returned, m.tasks_recovered),
            ),
            (
                "tasks lost / duplicated",
                format!("{} / {}", t.lost, t.duplicated),
            ),
        ]);
    }
    if !report.complete {
        rows.push(("complete", "no: interrupted".into()));
    }
    if !report.degraded.is_empty() {
        rows.push(("degraded", report.degraded.join("\n")));
    }
    for (k, v) in rows {
        mission.add_row([k.to_string(), v]);
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "HGMP mission: {}x{} grid, {} agents, {} tasks, q_max {}, rho_h/rho_g {}",
        params.grid_width,
        params.grid_height,
        params.agent_count(),
        params.tasks,
        params.gatherer_queue,
        if params.rho_gatherer > 0.0 {
            num(params.rho_hunter / params.rho_gatherer)
        } else {
            "inf".into()
        }
    );
    let _ = writeln!(out, "{agents}");
    let _ = writeln!(out, "{mission}");
    let _ = writeln!(
        out,
        "eta = tasks / cost; an agent with no task and no cost has eta 0."
    );
    out
}

/// The one-line message of a mission that ran to its end but is degraded (exit code 3).
pub fn degraded_message(report: &Report) -> String {
    format!(
        "the mission ran to its end, but its results may differ from the in-process run of the \
         same config and seed: {}",
        report.degraded.join("; ")
    )
}

/// `alive`, or when it was lost and whether it came back.
fn agent_status(a: &hgmp_model::metrics::AgentReport) -> String {
    match (a.alive, a.lost_at, a.rejoined_at) {
        (true, None, _) => "alive".into(),
        (true, Some(l), Some(r)) => format!("lost in tick {l}, back in tick {r}"),
        (true, Some(l), None) => format!("lost in tick {l}, back"),
        (false, Some(l), _) => format!("lost in tick {l}"),
        (false, None, _) => "lost".into(),
    }
}
