//! The mission report as files: JSON (everything, stable field names and order, so that the
//! same mission gives the same bytes) and CSV (one row per agent).

use hgmp_model::metrics::{AgentReport, FaultLog, MissionReport, Report, TaskTally};
use hgmp_model::params::Params;
use serde::Serialize;

/// The version of the report layout; bump it when a field changes meaning.
pub const REPORT_VERSION: u32 = 3;

/// What `--json` writes.
#[derive(Serialize)]
pub struct JsonReport<'a> {
    pub report_version: u32,
    pub hgmp_version: &'static str,
    /// False: the mission was interrupted; the numbers are those of `mission.ticks` ticks.
    pub complete: bool,
    /// Why the results may differ from the in-process run (empty: they cannot).
    pub degraded: &'a [String],
    pub config: &'a Params,
    pub mission: &'a MissionReport,
    /// Where the tasks are: `lost` and `duplicated` must be 0.
    pub tasks: &'a TaskTally,
    /// Injected faults, detections and recoveries (empty without faults).
    pub faults: &'a FaultLog,
    pub agents: &'a [AgentReport],
}

/// The JSON text of a report. Non-finite numbers (an infinite eta) are written as `null`. It
/// does not say which transport ran the mission: every transport must give the same bytes.
pub fn to_json(params: &Params, report: &Report) -> String {
    let j = JsonReport {
        report_version: REPORT_VERSION,
        hgmp_version: env!("CARGO_PKG_VERSION"),
        complete: report.complete,
        degraded: &report.degraded,
        config: params,
        mission: &report.mission,
        tasks: &report.tasks,
        faults: &report.faults,
        agents: &report.agents,
    };
    let mut s = serde_json::to_string_pretty(&j).expect("a report always serialises");
    s.push('\n');
    s
}

/// The CSV text of the per-agent table, with a header row.
pub fn to_csv(report: &Report) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for a in &report.agents {
        w.serialize(a)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8(bytes).expect("csv of numbers and names is UTF-8"))
}

/// Read back a JSON report (`config` and the versions are ignored).
pub fn from_json(text: &str) -> Result<Report, serde_json::Error> {
    serde_json::from_str(text)
}
