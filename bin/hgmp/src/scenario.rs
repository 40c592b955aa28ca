//! `hgmp scenario FILE...`: run each scenario (a mission config with `[[faults]]`, `[restart]`
//! and `[[expect]]`) as real processes, check its expectations against the report, print one
//! line per expectation, and optionally write JUnit XML for CI systems.
//!
//! An expectation's `check` is an `hgmp_config::check::Check` (its module lists the forms),
//! read with the config; the report paths it names are checked against the report's layout
//! before anything runs (`mission.gamma_tt` is refused, with "did you mean `mission.gamma_t`").
//!
//! `at = T` checks the report as it was after T ticks instead of at the end. `run.leftovers`
//! counts what the mission left on the machine (shared memory, files, processes) and
//! `run.seconds` is its wall-clock time.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use clap::Args;
use serde_json::Value;

use crate::Failure;
use hgmp_config::check::{Check, Operand};

#[derive(Args, Debug)]
pub struct ScenarioArgs {
    /// Scenario files (TOML: a mission config with [[faults]], [restart] and [[expect]]).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Also write the results as JUnit XML (one test suite per scenario).
    #[arg(long, value_name = "PATH")]
    pub junit: Option<PathBuf>,
    /// Override a config key of every scenario (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Write each scenario's report to DIR/<file stem>.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write one log file per process under DIR/<file stem>/.
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    #[command(flatten)]
    pub memory: crate::memory::MemoryArgs,
}

/// One expectation's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub check: String,
    pub at: Option<u32>,
    pub pass: bool,
    /// What was observed (or why it could not be checked).
    pub observed: String,
}

/// A number of `v` at the dotted `path` (array indices as numbers; `true`/`false` as 1/0).
fn number_at(v: &Value, path: &str) -> Result<f64, String> {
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

fn operand(v: &Value, o: &Operand) -> Result<f64, String> {
    match o {
        Operand::Number(x) => Ok(*x),
        Operand::Path(p) => number_at(v, p),
    }
}

/// Whether `agent` is counted in at the end: its last detection is followed by a recovery.
fn alive(v: &Value, agent: &str) -> bool {
    let last = |key: &str| {
        v["faults"][key]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|e| e["agent"] == agent)
            .filter_map(|e| e["tick"].as_u64())
            .max()
    };
    match (last("detections"), last("recoveries")) {
        (None, _) => true,
        (Some(d), Some(r)) => r > d,
        (Some(_), None) => false,
    }
}

/// The shape of a report as `hgmp scenario` reads it (every array with one element), to check
/// the paths of `[[expect]]` before a mission runs.
fn report_shape(params: &hgmp_model::params::Params) -> Value {
    use hgmp_model::metrics::{Detection, FaultRecord, Recovery};
    let mut r = hgmp_model::world::World::new(params)
        .expect("a validated mission builds")
        .report();
    r.faults.events.push(FaultRecord {
        tick: 0,
        kind: String::new(),
        agent: String::new(),
        executed: true,
        note: String::new(),
    });
    r.faults.detections.push(Detection {
        agent: String::new(),
        tick: 0,
        how: String::new(),
        after_ticks: Some(0),
        after_ms: Some(0.0),
    });
    r.faults.recoveries.push(Recovery {
        agent: String::new(),
        tick: 0,
        how: String::new(),
        tasks_recovered: 0,
    });
    r.degraded.push(String::new());
    let mut v: Value = serde_json::from_str(&hgmp_engine::output::to_json(params, &r))
        .expect("a report reads back");
    v["run"] = serde_json::json!({ "leftovers": 0, "seconds": 0.0 });
    v
}

/// Whether `path` names something of a report of `shape`; else what is wrong, with the
/// closest name at the step that failed.
fn known_path(shape: &Value, path: &str) -> Result<(), String> {
    let mut cur = shape;
    let mut done = Vec::new();
    for seg in path.split('.') {
        let next = match cur {
            Value::Object(m) => m.get(seg),
            // Any index: the shape has one element of each array.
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
                    hgmp_config::check::did_you_mean(seg, &keys)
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

/// Check one expectation against a report (as JSON, with `run` added).
pub fn check(v: &Value, c: &Check) -> Result<(bool, String), String> {
    match c {
        Check::Invariant => {
            let (lost, dup, breaks) = (
                number_at(v, "tasks.lost")?,
                number_at(v, "tasks.duplicated")?,
                number_at(v, "tasks.invariant_breaks")?,
            );
            Ok((
                lost == 0.0 && dup == 0.0 && breaks == 0.0,
                format!("lost {lost}, duplicated {dup}, ticks broken {breaks}"),
            ))
        }
        Check::Agent { agent, alive: want } => {
            let a = alive(v, &agent.to_string());
            Ok((a == *want, if a { "alive" } else { "dead" }.into()))
        }
        Check::DetectedWithin(k) => {
            let injected = number_at(v, "faults.injected")? as u64;
            let worst = v["faults"]["detections"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|d| d["after_ticks"].as_u64())
                .collect::<Vec<_>>();
            let detected = worst.len() as u64;
            let max = worst.iter().copied().max();
            Ok((
                detected == injected && max.is_none_or(|m| m <= *k),
                format!(
                    "{detected} of {injected} detected, at most {} ticks after",
                    max.map_or("-".into(), |m| m.to_string())
                ),
            ))
        }
        Check::RecoveredWithin(k) => {
            let empty = Vec::new();
            let recs = v["faults"]["recoveries"].as_array().unwrap_or(&empty);
            let dets = v["faults"]["detections"].as_array().unwrap_or(&empty);
            let ticks = number_at(v, "mission.ticks")? as u64;
            let (mut ok, mut worst, mut counted) = (true, 0, 0);
            for d in dets {
                let (Some(agent), Some(t)) = (d["agent"].as_str(), d["tick"].as_u64()) else {
                    continue;
                };
                if t + k >= ticks {
                    continue; // too close to the end to tell
                }
                counted += 1;
                let back = recs
                    .iter()
                    .filter(|r| r["agent"] == agent)
                    .filter_map(|r| r["tick"].as_u64())
                    .find(|&r| r > t);
                match back {
                    Some(r) => {
                        worst = worst.max(r - t);
                        ok &= r - t <= *k;
                    }
                    None => ok = false,
                }
            }
            Ok((
                ok,
                format!("{counted} losses, back at most {worst} ticks later"),
            ))
        }
        Check::Compare { lhs, op, rhs } => {
            let (a, b) = (operand(v, lhs)?, operand(v, rhs)?);
            Ok((op.holds(a, b), format!("{lhs} = {a}")))
        }
    }
}

/// What `hgmp scenario` reports for one file.
pub struct ScenarioResult {
    pub name: String,
    pub outcomes: Vec<Outcome>,
    pub seconds: f64,
    /// The scenario could not run at all.
    pub error: Option<String>,
}

fn run_one(path: &Path, args: &ScenarioArgs) -> Result<ScenarioResult, Failure> {
    let name = path
        .file_stem()
        .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    let mission = hgmp_config::load_mission(path, &args.overrides)
        .map_err(|e| Failure::Input(e.to_string()))?;
    if mission.expect.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no [[expect]] entries: nothing to check",
            path.display()
        )));
    }
    // Bad checks are the user's mistake: refuse them before anything runs (their syntax was
    // checked with the config; here the report paths they name).
    let shape = report_shape(&mission.params);
    for e in &mission.expect {
        for p in e.check.paths() {
            known_path(&shape, p).map_err(|why| {
                Failure::Input(format!("{}: `{}`: {why}", path.display(), e.check))
            })?;
        }
    }
    let mut snapshots: Vec<u32> = mission.expect.iter().filter_map(|e| e.at).collect();
    snapshots.sort();
    snapshots.dedup();
    let launch = hgmp_ipc::launch::LaunchArgs {
        exe: std::env::current_exe().context("finding the hgmp executable")?,
        mission: None,
        config: Some(path.to_owned()),
        overrides: args.overrides.clone(),
        log_dir: args.log_dir.as_ref().map(|d| d.join(&name)),
        faults: Vec::new(),
        snapshots,
        world_args: Vec::new(),
        remote: Vec::new(),
        restart: None,
        timings: Default::default(),
    };
    let start = Instant::now();
    let launched = match hgmp_ipc::launch::launch(&launch, |_| {}) {
        Ok(l) => l,
        Err(e) => {
            return Ok(ScenarioResult {
                name,
                outcomes: Vec::new(),
                seconds: start.elapsed().as_secs_f64(),
                error: Some(e.to_string()),
            });
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let left = launched.leftovers.len() + crate::procs::processes_naming(&launched.mission);
    let with_run = |text: &str| -> Result<Value, String> {
        let mut v: Value =
            serde_json::from_str(text).map_err(|e| format!("reading the report: {e}"))?;
        v["run"] = serde_json::json!({ "leftovers": left, "seconds": seconds });
        Ok(v)
    };
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let file = dir.join(format!("{name}.json"));
        std::fs::write(&file, &launched.report_json)
            .with_context(|| format!("writing {}", file.display()))?;
    }
    let end = with_run(&launched.report_json);
    let outcomes = mission
        .expect
        .iter()
        .map(|e| {
            let report = match e.at {
                None => end.clone(),
                Some(t) => launched
                    .snapshots
                    .iter()
                    .find(|s| s.0 == t)
                    .ok_or_else(|| format!("the mission did not reach tick {t}"))
                    .and_then(|s| with_run(&s.1)),
            };
            let (pass, observed) = match report.and_then(|v| check(&v, &e.check)) {
                Ok(r) => r,
                Err(why) => (false, why),
            };
            Outcome {
                check: e.check.to_string(),
                at: e.at,
                pass,
                observed,
            }
        })
        .collect();
    Ok(ScenarioResult {
        name,
        outcomes,
        seconds,
        error: None,
    })
}

fn junit(results: &[ScenarioResult]) -> quick_junit::Report {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut report = Report::new("hgmp scenario");
    for r in results {
        let mut suite = TestSuite::new(r.name.as_str());
        suite.set_time(std::time::Duration::from_secs_f64(r.seconds));
        if let Some(e) = &r.error {
            let mut status = TestCaseStatus::non_success(NonSuccessKind::Error);
            status.set_message(e.as_str());
            suite.add_test_case(TestCase::new("run", status));
        }
        for o in &r.outcomes {
            let name = match o.at {
                Some(t) => format!("{} (at tick {t})", o.check),
                None => o.check.clone(),
            };
            let status = if o.pass {
                TestCaseStatus::success()
            } else {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(format!("observed: {}", o.observed));
                s
            };
            let mut case = TestCase::new(name, status);
            case.set_classname(r.name.as_str());
            suite.add_test_case(case);
        }
        report.add_test_suite(suite);
    }
    report
}

pub fn scenario(args: ScenarioArgs) -> Result<(), Failure> {
    // Every file is read and its checks parsed, and every output checked, before any runs.
    let budget = args.memory.budget();
    for f in &args.files {
        let m = hgmp_config::load_mission(f, &args.overrides)
            .map_err(|e| Failure::Input(e.to_string()))?;
        budget.check_mission(&m.params, true).map_err(|e| match e {
            Failure::Input(why) => Failure::Input(format!("{}: {why}", f.display())),
            other => other,
        })?;
    }
    let mut outputs = crate::outputs::Outputs::default()
        .file("--junit", args.junit.as_deref())
        .dir("--out", args.out.as_deref())
        .dir("--log-dir", args.log_dir.as_deref());
    for f in &args.files {
        outputs = outputs.input("the scenario file", Some(f));
    }
    crate::outputs::check_outputs(&outputs)?;
    let mut results = Vec::new();
    for f in &args.files {
        let r = run_one(f, &args)?;
        println!("scenario {} ({:.1} s)", r.name, r.seconds);
        if let Some(e) = &r.error {
            println!("  ERROR {e}");
        }
        for o in &r.outcomes {
            let at = o.at.map_or(String::new(), |t| format!(" at tick {t}"));
            println!(
                "  {} {}{at}: observed {}",
                if o.pass { "PASS" } else { "FAIL" },
                o.check,
                o.observed
            );
        }
        results.push(r);
    }
    if let Some(path) = &args.junit {
        let xml = junit(&results)
            .to_string()
            .map_err(|e| anyhow!("writing JUnit XML: {e}"))?;
        std::fs::write(path, xml).with_context(|| format!("writing {}", path.display()))?;
    }
    let failed: usize = results
        .iter()
        .map(|r| r.outcomes.iter().filter(|o| !o.pass).count() + r.error.is_some() as usize)
        .sum();
    let total: usize = results.iter().map(|r| r.outcomes.len()).sum();
    println!(
        "{} of {total} expectations passed in {} scenarios",
        total - failed.min(total),
        results.len()
    );
    if failed > 0 {
        return Err(Failure::Run(anyhow!("{failed} expectations failed")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> Value {
        serde_json::json!({
            "mission": { "gathered": 25, "ticks": 300 },
            "tasks": { "lost": 0, "duplicated": 0, "invariant_breaks": 0 },
            "faults": {
                "injected": 2, "detected": 2,
                "detections": [
                    { "agent": "gatherer:1", "tick": 100, "after_ticks": 0 },
                    { "agent": "hunter:0", "tick": 151, "after_ticks": 1 }
                ],
                "recoveries": [ { "agent": "gatherer:1", "tick": 101 } ]
            }
        })
    }

    #[test]
    fn checks_read_the_report() {
        let v = report();
        for (text, pass) in [
            ("tasks.lost == 0", true),
            ("mission.gathered >= 20", true),
            ("mission.gathered > 25", false),
            ("faults.detected == faults.injected", true),
            ("faults.detections.1.after_ticks <= 1", true),
            ("invariant", true),
            ("agent gatherer:1 alive", true),
            ("agent hunter:0 dead", true),
            ("agent hunter:2 alive", true),
            ("detected within 1", true),
            ("detected within 0", false),
            ("recovered within 5", false),
        ] {
            let c = Check::parse(text).unwrap();
            let (got, observed) = check(&v, &c).unwrap();
            assert_eq!(got, pass, "{text}: {observed}");
        }
        let gone = Check::parse("tasks.gone == 0").unwrap();
        assert!(check(&v, &gone).unwrap_err().contains("no `tasks.gone`"));
    }

    #[test]
    fn report_paths_are_checked_before_a_run_with_a_suggestion() {
        let shape = report_shape(&hgmp_model::params::Params::paper());
        for ok in [
            "mission.gamma_t",
            "tasks.lost",
            "faults.detections.3.after_ticks",
            "agents.5.eta",
            "run.leftovers",
            "config.gatherer_queue",
        ] {
            known_path(&shape, ok).unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        let e = known_path(&shape, "mission.gamma_tt").unwrap_err();
        assert!(e.contains("did you mean `mission.gamma_t`?"), "{e}");
        let e = known_path(&shape, "faults.detections.after_ticks").unwrap_err();
        assert!(e.contains("is a list"), "{e}");
    }

    #[test]
    fn junit_has_a_case_per_expectation() {
        let r = ScenarioResult {
            name: "chaos".into(),
            outcomes: vec![
                Outcome {
                    check: "tasks.lost == 0".into(),
                    at: None,
                    pass: true,
                    observed: "0".into(),
                },
                Outcome {
                    check: "mission.gathered >= 20".into(),
                    at: Some(500),
                    pass: false,
                    observed: "mission.gathered = 3".into(),
                },
            ],
            seconds: 1.5,
            error: None,
        };
        let xml = junit(&[r]).to_string().unwrap();
        assert!(
            xml.contains("<testsuite name=\"chaos\" tests=\"2\""),
            "{xml}"
        );
        assert!(xml.contains("failures=\"1\""), "{xml}");
        assert!(xml.contains("observed: mission.gathered = 3"), "{xml}");
    }
}
