//! A check evaluated over what a mission gave: the model's report (at the end, or after `at`
//! ticks), the mission's configuration, and what `hgmp scenario` measured of the run. A path
//! names a number as the JSON report does; the other checks read the report's typed fields.

use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use serde::Serialize;

use super::check::{Check, Operand};
use super::layout::{number_at, tree};

/// What `hgmp scenario` measured of a run, beside the report: `run.leftovers` and
/// `run.seconds`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Run {
    /// What the mission left on the machine (shared memory, files, processes).
    pub leftovers: usize,
    /// Its wall-clock time.
    pub seconds: f64,
}

/// What a check reads.
#[derive(Clone, Copy, Debug)]
pub struct Observed<'a> {
    /// The mission's configuration (the report's `config`).
    pub params: &'a Params,
    pub report: &'a Report,
    pub run: Run,
}

/// Whether `agent` is counted in at the end: its last detection is followed by a recovery.
fn alive(r: &Report, agent: &str) -> bool {
    let detected = r.faults.detections.iter().filter(|d| d.agent == agent);
    let recovered = r.faults.recoveries.iter().filter(|d| d.agent == agent);
    match (
        detected.map(|d| d.tick).max(),
        recovered.map(|d| d.tick).max(),
    ) {
        (None, _) => true,
        (Some(d), Some(r)) => r > d,
        (Some(_), None) => false,
    }
}

fn recovered_within(r: &Report, k: u64) -> (bool, String) {
    let ticks = u64::from(r.mission.ticks);
    let (mut ok, mut worst, mut counted) = (true, 0, 0);
    for d in &r.faults.detections {
        let t = u64::from(d.tick);
        if t.saturating_add(k) >= ticks {
            continue; // too close to the end to tell
        }
        counted += 1;
        let back = r
            .faults
            .recoveries
            .iter()
            .filter(|x| x.agent == d.agent)
            .map(|x| u64::from(x.tick))
            .find(|&x| x > t);
        match back {
            Some(x) => {
                worst = worst.max(x - t);
                ok &= x - t <= k;
            }
            None => ok = false,
        }
    }
    (
        ok,
        format!("{counted} losses, back at most {worst} ticks later"),
    )
}

impl Check {
    /// Whether the check holds, and what was observed; `Err` when it cannot be checked (a path
    /// the report does not have, or not a number).
    pub fn evaluate(&self, o: &Observed<'_>) -> Result<(bool, String), String> {
        let r = o.report;
        match self {
            Check::Invariant => {
                let t = &r.tasks;
                Ok((
                    t.lost == 0 && t.duplicated == 0 && t.invariant_breaks == 0,
                    format!(
                        "lost {}, duplicated {}, ticks broken {}",
                        t.lost, t.duplicated, t.invariant_breaks
                    ),
                ))
            }
            Check::Agent { agent, alive: want } => {
                let a = alive(r, &agent.to_string());
                Ok((a == *want, if a { "alive" } else { "dead" }.into()))
            }
            Check::DetectedWithin(k) => {
                // The faults that lose their agent: a planned absence is not a loss to detect.
                let injected = r
                    .faults
                    .events
                    .iter()
                    .filter(|e| e.executed && matches!(e.kind.as_str(), "kill" | "crash"))
                    .count() as u64;
                let after: Vec<u64> = r
                    .faults
                    .detections
                    .iter()
                    .filter_map(|d| d.after_ticks.map(u64::from))
                    .collect();
                let detected = after.len() as u64;
                let max = after.iter().copied().max();
                Ok((
                    detected == injected && max.is_none_or(|m| m <= *k),
                    format!(
                        "{detected} of {injected} losses detected, at most {} ticks after",
                        max.map_or("-".into(), |m| m.to_string())
                    ),
                ))
            }
            Check::RecoveredWithin(k) => Ok(recovered_within(r, *k)),
            Check::Compare { lhs, op, rhs } => {
                let v = tree(o);
                let side = |x: &Operand| match x {
                    Operand::Number(n) => Ok(*n),
                    Operand::Path(p) => number_at(&v, p),
                };
                let (a, b) = (side(lhs)?, side(rhs)?);
                Ok((op.holds(a, b), format!("{lhs} = {a}")))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hgmp_model::metrics::{Detection, FaultRecord, Recovery};

    fn detection(agent: &str, tick: u32, after: u32) -> Detection {
        Detection {
            agent: agent.into(),
            tick,
            how: String::new(),
            after_ticks: Some(after),
        }
    }

    /// A report of 300 ticks with 25 gathered and two faults, the gatherer's recovered.
    fn report() -> Report {
        let mut r = super::super::layout::sample();
        r.mission.gathered = 25;
        r.mission.ticks = 300;
        r.faults.injected = 3;
        r.faults.detected = 2;
        let fault = |tick, kind: &str, agent: &str| FaultRecord {
            tick,
            kind: kind.into(),
            agent: agent.into(),
            executed: true,
            note: String::new(),
        };
        // A planned absence is not a loss: only the kill and the crash are to be detected.
        r.faults.events = vec![
            fault(100, "kill", "gatherer:1"),
            fault(120, "stop", "hunter:1"),
            fault(150, "crash", "hunter:0"),
        ];
        r.faults.detections = vec![
            detection("gatherer:1", 100, 0),
            detection("hunter:0", 151, 1),
        ];
        r.faults.recoveries = vec![Recovery {
            agent: "gatherer:1".into(),
            tick: 101,
            how: String::new(),
            tasks_recovered: 0,
        }];
        r.agents[0].eta = f64::INFINITY;
        r
    }

    #[test]
    fn checks_read_the_report() {
        let (params, r) = (Params::paper(), report());
        let o = Observed {
            params: &params,
            report: &r,
            run: Run {
                leftovers: 0,
                seconds: 1.5,
            },
        };
        for (text, pass) in [
            ("tasks.lost == 0", true),
            ("mission.gathered >= 20", true),
            ("mission.gathered > 25", false),
            ("faults.detected < faults.injected", true),
            ("faults.detections.1.after_ticks <= 1", true),
            ("config.gatherer_queue == 4", true),
            ("run.leftovers == 0", true),
            ("run.seconds < 2", true),
            ("complete == 1", true),
            ("agents.0.eta > 1e300", true),
            ("invariant", true),
            ("agent gatherer:1 alive", true),
            ("agent hunter:0 dead", true),
            ("agent hunter:2 alive", true),
            ("detected within 1", true),
            ("detected within 0", false),
            ("recovered within 5", false),
            ("recovered within 18446744073709551615", true),
        ] {
            let c = Check::parse(text).unwrap();
            let (got, observed) = c.evaluate(&o).unwrap();
            assert_eq!(got, pass, "{text}: {observed}");
        }
        let c = Check::parse("mission.gathered > 100").unwrap();
        assert_eq!(
            c.evaluate(&o).unwrap(),
            (false, "mission.gathered = 25".into())
        );
        let gone = Check::parse("tasks.gone == 0").unwrap();
        assert!(gone.evaluate(&o).unwrap_err().contains("no `tasks.gone`"));
        let text = Check::parse("faults.detections.0.agent == 0").unwrap();
        assert!(text.evaluate(&o).unwrap_err().contains("is not a number"));
    }
}
