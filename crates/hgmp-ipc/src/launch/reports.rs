//! The blocks a launched world sends over its output (its reports, digests and timings), and
//! the mission's result made from them: the final report, or the last partial one of a world
//! that did not finish.

use crate::supervise::BlockKind;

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
/// model's); none if the world sent neither.
pub fn collect(reports: Reports) -> Option<Collected> {
    let report_json = reports.final_report.or(reports.partial)?;
    Some(Collected {
        report_json,
        snapshots: reports.snapshots,
        digests: reports.digests,
        timings: reports.timings,
    })
}
