//! Why a multi-process mission's results may differ from the in-process run of the same config
//! and seed: the report's `degraded` lines. A mission whose list is empty delivered every
//! message of every phase and refused none, so it is the in-process mission; anything else is
//! named here, so
//! that no mission ends with exit code 0 and results that differ without saying so.

use crate::world::{Loss, Miss, Refused};
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Recovery;

/// The lines, in this order: why the mission stopped early, each loss the fault plan did not
/// make (and its return), each agent's missed deadlines, each agent's unanswered requests, the
/// messages refused and from whom.
pub(crate) fn reasons(
    stopped: Option<(u32, String)>,
    losses: &[Loss],
    misses: &[Miss],
    unanswered: &[(AgentId, u32)],
    recoveries: &[Recovery],
    refused: &Refused,
) -> Vec<String> {
    let mut out = Vec::new();
    if let Some((tick, why)) = stopped {
        out.push(format!("stopped after {tick} ticks: {why}"));
    }
    for l in losses.iter().filter(|l| !l.planned()) {
        let back = recoveries
            .iter()
            .find(|r| r.agent == l.agent.to_string() && r.tick > l.tick)
            .map(|r| format!("; back in tick {} ({})", r.tick, r.how))
            .unwrap_or_else(|| "; not back".into());
        out.push(format!(
            "{} lost in tick {}: {}{back}",
            l.agent, l.tick, l.why
        ));
    }
    let mut agents: Vec<AgentId> = misses.iter().map(|m| m.agent).collect();
    agents.sort();
    agents.dedup();
    for a in agents {
        let mine: Vec<&Miss> = misses.iter().filter(|m| m.agent == a).collect();
        let first = mine[0];
        out.push(format!(
            "{a} missed {} phase deadline{} (the first: phase {} in tick {}); its messages of \
             those phases were not used",
            mine.len(),
            if mine.len() == 1 { "" } else { "s" },
            first.phase,
            first.tick
        ));
    }
    for (a, n) in unanswered {
        out.push(format!(
            "{a} had no answer in time to {n} request{} to gatherers (taken as rejections)",
            if *n == 1 { "" } else { "s" }
        ));
    }
    out.extend(refused.line());
    out
}

/// A line for each replacement the fault plan had rejoin whose process did not join in time:
/// from then on the mission is not the planned one.
pub fn late_lines(late: &[(AgentId, u32)]) -> Vec<String> {
    late.iter()
        .map(|(a, t)| {
            format!(
                "{a} was to rejoin in tick {t}, but its process did not join in time: from then \
                 on the mission is not the planned one"
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clean_mission_has_no_reason_and_each_fault_has_one() {
        assert!(reasons(None, &[], &[], &[], &[], &Refused::default()).is_empty());
        let losses = [Loss {
            agent: AgentId::gatherer(1),
            tick: 17,
            why: "its process exited",
            how: crate::supervise::EXITED,
        }];
        let misses = [
            Miss {
                agent: AgentId::hunter(0),
                tick: 5,
                phase: "ready",
            },
            Miss {
                agent: AgentId::hunter(0),
                tick: 6,
                phase: "observe",
            },
        ];
        let back = [Recovery {
            agent: "gatherer:1".into(),
            tick: 18,
            how: "restart".into(),
            tasks_recovered: 2,
        }];
        let r = reasons(
            Some((40, "interrupted by a signal".into())),
            &losses,
            &misses,
            &[(AgentId::hunter(2), 1)],
            &back,
            &Refused {
                bridge: 4,
                ..Refused::default()
            },
        );
        assert_eq!(
            r,
            [
                "stopped after 40 ticks: interrupted by a signal",
                "gatherer:1 lost in tick 17: its process exited; back in tick 18 (restart)",
                "hunter:0 missed 2 phase deadlines (the first: phase ready in tick 5); its \
                 messages of those phases were not used",
                "hunter:2 had no answer in time to 1 request to gatherers (taken as rejections)",
                "4 invalid messages were refused: 4 refused by the bridge to other hosts",
            ]
        );
    }
}
