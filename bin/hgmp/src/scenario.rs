//! `hgmp scenario FILE...`: run each scenario (a mission config with `[[faults]]`, `[restart]`
//! and `[[expect]]`) as real processes, check its expectations against the report, print one
//! line per expectation, and optionally write JUnit XML for CI systems.
//!
//! An expectation's `check` is one of:
//! - `PATH OP VALUE`: a number of the JSON report by its dotted path (`tasks.lost`,
//!   `mission.gathered`, `faults.detections.0.after_ticks`, `run.leftovers`), OP one of
//!   `== != < <= > >=`, VALUE a number or another path (`faults.detected == faults.injected`);
//! - `invariant`: no task lost or counted twice, and the invariant held at every tick;
//! - `agent ROLE:INDEX alive` / `dead`: whether the world counted the agent in at the end;
//! - `detected within K`: every injected fault was detected at most K ticks after it;
//! - `recovered within K`: every detected fault's agent was back at most K ticks later.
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

fn operand(v: &Value, text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) => Ok(x),
        Err(_) => number_at(v, text),
    }
}

fn compare(a: f64, op: &str, b: f64) -> Result<bool, String> {
    Ok(match op {
        "==" => a == b,
        "!=" => a != b,
        "<" => a < b,
        "<=" => a <= b,
        ">" => a > b,
        ">=" => a >= b,
        _ => return Err(format!("unknown operator `{op}` (use == != < <= > >=)")),
    })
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

/// Whether `text` is a check this runner can read (before any mission runs).
pub fn syntax(text: &str) -> Result<(), String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let ticks = |k: &str| {
        k.parse::<u64>()
            .map(|_| ())
            .map_err(|_| format!("`{text}`: `{k}` is not a number of ticks"))
    };
    match words.as_slice() {
        ["invariant"] | ["agent", _, "alive" | "dead"] => Ok(()),
        ["detected" | "recovered", "within", k] => ticks(k),
        [_, op, _] => compare(0.0, op, 0.0)
            .map(|_| ())
            .map_err(|e| format!("`{text}`: {e}")),
        _ => Err(format!(
            "cannot read `{text}`: write PATH OP VALUE, invariant, agent ROLE:INDEX alive|dead, \
             detected within K or recovered within K"
        )),
    }
}

/// Check one expectation against a report (as JSON, with `run` added).
pub fn check(v: &Value, text: &str) -> Result<(bool, String), String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    match words.as_slice() {
        ["invariant"] => {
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
        ["agent", id, state @ ("alive" | "dead")] => {
            let a = alive(v, id);
            Ok((
                a == (*state == "alive"),
                if a { "alive" } else { "dead" }.into(),
            ))
        }
        ["detected", "within", k] => {
            let k: u64 = k
                .parse()
                .map_err(|_| format!("`{k}` is not a number of ticks"))?;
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
                detected == injected && max.is_none_or(|m| m <= k),
                format!(
                    "{detected} of {injected} detected, at most {} ticks after",
                    max.map_or("-".into(), |m| m.to_string())
                ),
            ))
        }
        ["recovered", "within", k] => {
            let k: u64 = k
                .parse()
                .map_err(|_| format!("`{k}` is not a number of ticks"))?;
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
                        ok &= r - t <= k;
                    }
                    None => ok = false,
                }
            }
            Ok((
                ok,
                format!("{counted} losses, back at most {worst} ticks later"),
            ))
        }
        [lhs, op, rhs] => {
            let (a, b) = (operand(v, lhs)?, operand(v, rhs)?);
            Ok((compare(a, op, b)?, format!("{lhs} = {a}")))
        }
        _ => Err(format!(
            "cannot read `{text}`: write PATH OP VALUE, invariant, agent ROLE:INDEX alive|dead, \
             detected within K or recovered within K"
        )),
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
    // Bad checks are the user's mistake: refuse them before anything runs.
    for e in &mission.expect {
        syntax(&e.check).map_err(|why| Failure::Input(format!("{}: {why}", path.display())))?;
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
        restart: None,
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
                check: e.check.clone(),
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
            let (got, observed) = check(&v, text).unwrap();
            assert_eq!(got, pass, "{text}: {observed}");
        }
        assert!(
            check(&v, "tasks.gone == 0")
                .unwrap_err()
                .contains("no `tasks.gone`")
        );
        assert!(
            check(&v, "tasks.lost ~ 0")
                .unwrap_err()
                .contains("operator")
        );
        assert!(
            syntax("make it so")
                .unwrap_err()
                .contains("unknown operator `it`")
        );
        assert!(syntax("make it").unwrap_err().starts_with("cannot read"));
        assert!(syntax("detected within soon").is_err());
        assert!(syntax("tasks.lost == 0").is_ok() && syntax("agent hunter:1 dead").is_ok());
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
