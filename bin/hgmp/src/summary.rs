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
    agents.set_header([
        "role",
        "id",
        "tasks",
        "cost",
        "distance",
        "eta",
        "incentive",
        "utility",
    ]);
    for a in &report.agents {
        agents.add_row([
            a.role.name().to_string(),
            a.id.to_string(),
            a.tasks.to_string(),
            format!("{:.1}", a.cost),
            format!("{:.1}", a.distance),
            num(a.eta),
            format!("{:.1}", a.incentive),
            format!("{:.1}", a.utility),
        ]);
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
