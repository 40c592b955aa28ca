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
    let agents = agents_table(report);
    let mission = mission_table(params, report);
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
    if let Some(why) = why_nothing_gathered(params, report) {
        let _ = writeln!(out, "{why}");
    }
    out
}

/// One row per agent; a status column only when an agent was lost.
fn agents_table(report: &Report) -> Table {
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
    agents
}

/// The mission's figures, with the faults' and the network's rows when there were any.
fn mission_table(params: &Params, report: &Report) -> Table {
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
        (
            match m.authors_count.as_deref() {
                // The authors' "gathered" is the agreements: say so beside the tasks gathered.
                Some("agreements") => "authors' score (of the agreements, their \"gathered\")",
                _ => "authors' score",
            },
            format!("{:.3}", m.authors_score),
        ),
    ];
    rows.extend(fault_rows(report));
    rows.extend(comms_rows(params, report));
    if !report.complete {
        rows.push(("complete", "no: interrupted".into()));
    }
    if !report.degraded.is_empty() {
        rows.push(("degraded", report.degraded.join("\n")));
    }
    for (k, v) in rows {
        mission.add_row([k.to_string(), v]);
    }
    mission
}

/// The faults' rows, none for a mission without faults.
fn fault_rows(report: &Report) -> Vec<(&'static str, String)> {
    let (m, f) = (&report.mission, &report.faults);
    let mut rows = Vec::new();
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
    rows
}

/// The negotiation's messages; what only an imperfect network has (losses, timeouts) on it
/// alone.
fn comms_rows(params: &Params, report: &Report) -> Vec<(&'static str, String)> {
    let m = &report.mission;
    let mut rows = Vec::new();
    if let Some(c) = &m.comms {
        let k = &c.total;
        rows.push((
            "messages sent / delivered / late",
            format!("{} / {} / {}", k.sent, k.delivered, k.late),
        ));
    }
    // On a perfect network nothing is lost, out of range or timed out.
    if let Some(c) = m.comms.as_ref().filter(|_| !params.comms.is_perfect()) {
        let k = &c.total;
        rows.extend([
            (
                "messages lost / out of range / in flight",
                format!("{} / {} / {}", k.lost, k.out_of_range, k.in_flight),
            ),
            (
                "timeouts / agreements voided",
                format!("{} / {}", c.timeouts, c.voided),
            ),
        ]);
    }
    rows
}

/// For a mission that gathered nothing, one line saying why, from what the report counted, so
/// that an empty result reads as the model's, not as a broken program. `None` if it gathered.
pub fn why_nothing_gathered(params: &Params, report: &Report) -> Option<String> {
    let m = &report.mission;
    if m.gathered > 0 || m.ticks == 0 {
        return None;
    }
    let ticks = m.ticks;
    let held = m.dropped_tasks + report.tasks.held + report.tasks.assigned;
    let why = if params.tasks == 0 {
        "the mission has no tasks (`mission.tasks` = 0)".to_string()
    } else if held == 0 && m.offers_sent == 0 {
        format!(
            "no agent found a task in {ticks} ticks (sensing radius {}, {} tasks on a {}x{} grid)",
            params.hunter_sensing_radius, params.tasks, params.grid_width, params.grid_height
        )
    } else if m.agreements == 0 && m.offers_sent == 0 && m.auctions == 0 {
        let g = &params.gatherer_margins;
        let r_u = g.alpha * params.reward_gather + g.beta * params.reward_extra;
        format!(
            "no gatherer ever sent readiness for an announced task: every one lay beyond the \
             gatherers' uncertainty radius R_u = alpha_g I_g + beta_g I_ex = {r_u:.1} (their cost \
             to it was higher), so the hunters dropped {} tasks ({} out of patience, {} \
             unprofitable); more gatherers, `reward.*` or `gatherer.alpha`/`beta` change that",
            m.dropped_tasks, m.dropped_patience, m.dropped_unprofitable
        )
    } else if m.agreements == 0 {
        format!(
            "no negotiation ended in an agreement: {} offers sent, {} rejected, {} auctions \
             failed (the hunters' and gatherers' profit intervals never met)",
            m.offers_sent, m.rejected_offers, m.failed_auctions
        )
    } else {
        format!(
            "{} agreements, but no gatherer reached its task within the {ticks} ticks",
            m.agreements
        )
    };
    Some(format!("nothing gathered: {why}."))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's defaults with seed 9 gather nothing: the summary says why.
    #[test]
    fn a_mission_that_gathers_nothing_says_why() {
        let mut params = Params::paper();
        params.seed = 9;
        let report = hgmp_engine::run_inproc(&params).unwrap();
        assert_eq!(report.mission.gathered, 0);
        let why = why_nothing_gathered(&params, &report).unwrap();
        assert!(
            why.starts_with("nothing gathered: no gatherer ever sent readiness"),
            "{why}"
        );
        assert!(
            why.contains("R_u = alpha_g I_g + beta_g I_ex = 42.0"),
            "{why}"
        );
        assert!(render(&params, &report).contains(&why));
        // A mission that gathered says nothing of the kind.
        params.seed = 7;
        let report = hgmp_engine::run_inproc(&params).unwrap();
        assert!(report.mission.gathered > 0);
        assert_eq!(why_nothing_gathered(&params, &report), None);
    }
}
