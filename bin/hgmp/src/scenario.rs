//! `hgmp scenario FILE...`: run each scenario (a mission config with `[[faults]]`, `[restart]`
//! and `[[expect]]`) as real processes, check its expectations against the report, print one
//! line per expectation, and optionally write JUnit XML for CI systems.
//!
//! The checks are `hgmp_config::expect`'s: read with the config, their report paths checked
//! against the report's layout before anything runs (`mission.gamma_tt` is refused, with "did
//! you mean `mission.gamma_t`"), and evaluated there over the typed report; this module runs the
//! missions and prints.
//!
//! `at = T` checks the report as it was after T ticks instead of at the end. `run.leftovers`
//! counts what the mission left on the machine (shared memory, files, processes) and
//! `run.seconds` is its wall-clock time.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use clap::Args;

use crate::Failure;
use hgmp_config::expect::{Observed, Run};

#[derive(Args, Debug)]
pub struct ScenarioArgs {
    /// Scenario files (TOML: a mission config with [[faults]], [restart] and [[expect]]).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Also write the results as JUnit XML (one test suite per scenario; `-`: standard output,
    /// and the rest to standard error).
    #[arg(long, value_name = "PATH|-")]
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
    hgmp_config::expect::check_paths(&mission.expect, &mission.params)
        .map_err(|why| Failure::Input(format!("{}: {why}", path.display())))?;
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
    let run = Run {
        leftovers: launched.leftovers.len() + crate::procs::processes_naming(&launched.mission),
        seconds,
    };
    let read = |text: &str| {
        hgmp_engine::output::from_json(text).map_err(|e| format!("reading the report: {e}"))
    };
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let file = dir.join(format!("{name}.json"));
        std::fs::write(&file, &launched.report_json)
            .with_context(|| format!("writing {}", file.display()))?;
    }
    let end = read(&launched.report_json);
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
                    .and_then(|s| read(&s.1)),
            };
            let evaluated = report.and_then(|r| {
                e.check.evaluate(&Observed {
                    params: &mission.params,
                    report: &r,
                    run,
                })
            });
            let (pass, observed) = match evaluated {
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
    // `--junit -`: the XML on standard output, the rest on standard error.
    let stdout = crate::outputs::any_stdout(&[args.junit.as_deref()]);
    let say = |text: String| crate::outputs::say(&format!("{text}\n"), stdout);
    let mut results = Vec::new();
    for f in &args.files {
        let r = run_one(f, &args)?;
        say(format!("scenario {} ({:.1} s)", r.name, r.seconds));
        if let Some(e) = &r.error {
            say(format!("  ERROR {e}"));
        }
        for o in &r.outcomes {
            let at = o.at.map_or(String::new(), |t| format!(" at tick {t}"));
            say(format!(
                "  {} {}{at}: observed {}",
                if o.pass { "PASS" } else { "FAIL" },
                o.check,
                o.observed
            ));
        }
        results.push(r);
    }
    if let Some(path) = &args.junit {
        let xml = junit(&results)
            .to_string()
            .map_err(|e| anyhow!("writing JUnit XML: {e}"))?;
        crate::outputs::write_report(path, &xml)?;
    }
    let failed: usize = results
        .iter()
        .map(|r| r.outcomes.iter().filter(|o| !o.pass).count() + r.error.is_some() as usize)
        .sum();
    let total: usize = results.iter().map(|r| r.outcomes.len()).sum();
    say(format!(
        "{} of {total} expectations passed in {} scenarios",
        total - failed.min(total),
        results.len()
    ));
    if failed > 0 {
        return Err(Failure::Run(anyhow!("{failed} expectations failed")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
