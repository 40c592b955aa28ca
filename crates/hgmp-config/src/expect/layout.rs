//! The report's layout, from its types: the tree a path walks is the typed report serialized
//! as the JSON report is (with `run`), and the paths of a scenario's checks are checked before
//! anything runs against the tree of a sample report of the mission (every list one element
//! long), so that `mission.gamma_tt` is refused with "did you mean `mission.gamma_t`?".

use hgmp_model::comms::Tally;
use hgmp_model::messages::Role;
use hgmp_model::metrics::{
    AgentReport, Detection, FaultLog, FaultRecord, MissionReport, Recovery, Report, TaskTally,
};
use hgmp_model::params::Params;
use serde::Serialize;
use serde_json::Value;

use super::Expectation;
use super::eval::{Observed, Run};

/// The report as `hgmp run --json` writes it (its versions aside), and `run`.
pub(crate) fn tree(o: &Observed<'_>) -> Value {
    #[derive(Serialize)]
    struct View<'a> {
        complete: bool,
        degraded: &'a [String],
        config: &'a Params,
        mission: &'a MissionReport,
        tasks: &'a TaskTally,
        faults: &'a FaultLog,
        agents: &'a [AgentReport],
        run: Run,
    }
    let r = o.report;
    serde_json::to_value(View {
        complete: r.complete,
        degraded: &r.degraded,
        config: o.params,
        mission: &r.mission,
        tasks: &r.tasks,
        faults: &r.faults,
        agents: &r.agents,
        run: o.run,
    })
    .expect("a report always serialises")
}

/// A number of `v` at the dotted `path` (array indices as numbers; `true`/`false` as 1/0, null
/// as infinity, a list as its length).
pub(crate) fn number_at(v: &Value, path: &str) -> Result<f64, String> {
    let mut cur = v;
    for seg in path.split('.') {
        cur = match cur {
            Value::Object(m) => m.get(seg),
            Value::Array(a) => seg.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        }
        .ok_or_else(|| format!("the report has no `{path}`"))?;
    }
    match cur {
        Value::Number(n) => n
            .as_f64()
            .ok_or_else(|| format!("`{path}` is not a number")),
        Value::Bool(b) => Ok(if *b { 1.0 } else { 0.0 }),
        Value::Null => Ok(f64::INFINITY),
        Value::Array(a) => Ok(a.len() as f64),
        _ => Err(format!("`{path}` is not a number")),
    }
}

/// A report of any mission with one element in every list and the `comms` section
/// (every network counts its messages): every path a report can have.
pub(crate) fn sample() -> Report {
    let mission = MissionReport {
        eta_t_per_tick: vec![0.0],
        comms: Some(Tally::default().report(0)),
        ..MissionReport::default()
    };
    let faults = FaultLog {
        events: vec![FaultRecord {
            tick: 0,
            kind: String::new(),
            agent: String::new(),
            executed: true,
            note: String::new(),
        }],
        detections: vec![Detection {
            agent: String::new(),
            tick: 0,
            how: String::new(),
            after_ticks: Some(0),
        }],
        recoveries: vec![Recovery {
            agent: String::new(),
            tick: 0,
            how: String::new(),
            tasks_recovered: 0,
        }],
        ..FaultLog::default()
    };
    let agent = AgentReport {
        role: Role::Hunter,
        id: 0,
        tasks: 0,
        cost: 0.0,
        eta: 0.0,
        distance: 0.0,
        unattributed: 0.0,
        incentive: 0.0,
        utility: 0.0,
        authors_score: 0.0,
        alive: true,
        lost_at: None,
        rejoined_at: None,
    };
    Report {
        mission,
        agents: vec![agent],
        tasks: TaskTally::default(),
        faults,
        complete: true,
        degraded: vec![String::new()],
    }
}

/// Whether `path` names something in `shape`; else what is wrong, with the closest name at the
/// step that failed.
fn known_path(shape: &Value, path: &str) -> Result<(), String> {
    let mut cur = shape;
    let mut done = Vec::new();
    for seg in path.split('.') {
        let next = match cur {
            Value::Object(m) => m.get(seg),
            // Any index: the shape has one element of each list.
            Value::Array(a) => seg.parse::<usize>().ok().and(a.first()),
            _ => None,
        };
        let Some(next) = next else {
            let here = if done.is_empty() {
                String::new()
            } else {
                format!("{}.", done.join("."))
            };
            let hint = match cur {
                Value::Object(m) => {
                    let keys: Vec<&str> = m.keys().map(String::as_str).collect();
                    did_you_mean(seg, &keys)
                        .map(|k| format!(": did you mean `{here}{k}`?"))
                        .unwrap_or_else(|| format!(" (under `{here}`: {})", keys.join(", ")))
                }
                Value::Array(_) => format!(": `{here}` is a list, index it by number"),
                _ => format!(": `{}` is a number", done.join(".")),
            };
            return Err(format!("the report has no `{path}`{hint}"));
        };
        done.push(seg);
        cur = next;
    }
    Ok(())
}

/// Check the report paths of `expect` against the layout of a report of the mission of
/// `params`, before it runs: the first unknown one, as "`check`: why".
pub fn check_paths(expect: &[Expectation], params: &Params) -> Result<(), String> {
    let report = sample();
    let shape = tree(&Observed {
        params,
        report: &report,
        run: Run::default(),
    });
    for e in expect {
        for p in e.check.paths() {
            known_path(&shape, p).map_err(|why| format!("`{}`: {why}", e.check))?;
        }
    }
    Ok(())
}

/// The candidate closest to `unknown` when it is close enough to be a likely typo.
pub fn did_you_mean<'a>(unknown: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let tolerance = (unknown.chars().count() / 4).max(1);
    candidates
        .iter()
        .map(|c| (crate::suggest::distance(unknown, c), *c))
        .min()
        .filter(|(d, _)| *d <= tolerance)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expect::Check;

    fn shape(params: &Params) -> Value {
        let report = sample();
        tree(&Observed {
            params,
            report: &report,
            run: Run::default(),
        })
    }

    #[test]
    fn report_paths_are_checked_before_a_run_with_a_suggestion() {
        let s = shape(&Params::paper());
        for ok in [
            "mission.gamma_t",
            "tasks.lost",
            "faults.detections.3.after_ticks",
            "agents.5.eta",
            "run.leftovers",
            "config.gatherer_queue",
            "mission.eta_t_per_tick.7",
        ] {
            known_path(&s, ok).unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        let e = known_path(&s, "mission.gamma_tt").unwrap_err();
        assert!(e.contains("did you mean `mission.gamma_t`?"), "{e}");
        let e = known_path(&s, "faults.detections.after_ticks").unwrap_err();
        assert!(e.contains("is a list"), "{e}");
        let e = known_path(&s, "tasks.lost.x").unwrap_err();
        assert!(e.contains("`tasks.lost` is a number"), "{e}");
        // The negotiation's counts exist on every network.
        known_path(&s, "mission.comms.by_kind.offer.lost").unwrap();
        let mut lossy = Params::paper();
        lossy.comms.loss = 0.1;
        known_path(&shape(&lossy), "mission.comms.by_kind.offer.lost").unwrap();
        known_path(&shape(&lossy), "config.comms.loss").unwrap();
    }

    #[test]
    fn the_first_unknown_path_of_a_scenario_is_named() {
        let expect: Vec<Expectation> = ["tasks.lost == 0", "mission.gamma_tt > mission.gamma_t"]
            .iter()
            .map(|c| Expectation {
                check: Check::parse(c).unwrap(),
                at: None,
            })
            .collect();
        let e = check_paths(&expect, &Params::paper()).unwrap_err();
        assert!(
            e.starts_with("`mission.gamma_tt > mission.gamma_t`: the report has no"),
            "{e}"
        );
        check_paths(&expect[..1], &Params::paper()).unwrap();
        assert_eq!(
            did_you_mean("gamma_tt", &["gamma_t", "ticks", "eta_t"]),
            Some("gamma_t")
        );
        assert_eq!(did_you_mean("zzzzzz", &["gamma_t"]), None);
    }
}
