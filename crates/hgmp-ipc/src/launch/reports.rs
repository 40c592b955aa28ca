//! The blocks a launched world sends over its output (its reports, digests and timings), and
//! the mission's result made from them: the final report, or the last partial one of a world
//! that did not finish.

use crate::error::IpcError;
use crate::supervise::BlockKind;
use hgmp_model::params::Params;

/// What the world sent, by kind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reports {
    pub final_report: Option<String>,
    /// The last report so far (marked incomplete), sent every few ticks.
    pub partial: Option<String>,
    pub digests: String,
    /// The reports after the ticks of `--snapshot-at`, in the order they came.
    pub snapshots: Vec<(u32, String)>,
    pub timings: Option<String>,
}

impl Reports {
    pub fn take(&mut self, kind: BlockKind, text: String) {
        match kind {
            BlockKind::Final => self.final_report = Some(text),
            BlockKind::Partial => self.partial = Some(text),
            BlockKind::Snapshot(tick) => self.snapshots.push((tick, text)),
            BlockKind::Timings => self.timings = Some(text),
            BlockKind::Digests => self.digests = text,
        }
    }
}

/// A mission's result as the launcher hands it back.
#[derive(Clone, Debug, PartialEq)]
pub struct Collected {
    pub report_json: String,
    pub snapshots: Vec<(u32, String)>,
    pub digests: String,
    /// The world's timings book, as it sent it.
    pub timings: Option<String>,
}

/// The mission's report: the final one, or else the last partial one (a world that was killed
/// or interrupted leaves that, marked incomplete), as the world wrote it (its `faults` are the
/// model's); none if the world sent neither. `died`: how the world's process ended if it
/// failed, which a partial report then gives as the first `degraded` line (the world could not
/// say it).
pub fn collect(
    reports: Reports,
    params: &Params,
    died: Option<&str>,
) -> Result<Option<Collected>, IpcError> {
    let died = died.filter(|_| reports.final_report.is_none());
    let Some(report_json) = reports.final_report.or(reports.partial) else {
        return Ok(None);
    };
    let mut out = Collected {
        report_json,
        snapshots: reports.snapshots,
        digests: reports.digests,
        timings: reports.timings,
    };
    if let Some(why) = died {
        let mut report =
            hgmp_engine::output::from_json(&out.report_json).map_err(IpcError::WorldReport)?;
        let upto = report.mission.ticks;
        if !report
            .degraded
            .first()
            .is_some_and(|d| d.starts_with("stopped after"))
        {
            report
                .degraded
                .insert(0, format!("stopped after {upto} ticks: {why}"));
        }
        report.complete = false;
        out.report_json = hgmp_engine::output::to_json(params, &report);
    }
    Ok(Some(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(ticks: u32) -> (Params, String) {
        let mut p = Params::paper();
        p.iterations = ticks;
        let r = hgmp_engine::run_inproc(&p).unwrap();
        (p.clone(), hgmp_engine::output::to_json(&p, &r))
    }

    #[test]
    fn a_partial_report_of_a_dead_world_says_how_it_died_and_a_final_one_is_kept() {
        let (p, partial) = report(4);
        let reports = Reports {
            partial: Some(partial.clone()),
            ..Reports::default()
        };
        let why = "the world process died, signal 9 (SIGKILL)";
        let got = collect(reports.clone(), &p, Some(why)).unwrap().unwrap();
        let mut want = hgmp_engine::output::from_json(&partial).unwrap();
        want.degraded
            .insert(0, format!("stopped after 4 ticks: {why}"));
        want.complete = false;
        assert_eq!(got.report_json, hgmp_engine::output::to_json(&p, &want));
        // Nothing to say: the world's bytes.
        let got = collect(reports, &p, None).unwrap().unwrap();
        assert_eq!(got.report_json, partial);
        // A final report says itself how the mission ended.
        let (_, fin) = report(6);
        let reports = Reports {
            final_report: Some(fin.clone()),
            ..Reports::default()
        };
        let got = collect(reports, &p, Some(why)).unwrap().unwrap();
        assert_eq!(got.report_json, fin);
    }
}
