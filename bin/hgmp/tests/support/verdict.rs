//! How the soak judges a multi-process run against the in-process run of the same config:
//! identical (exit code 0 and the same bytes), degraded and named (exit code 3 or 1 with the
//! reason), a lie (a different result it does not name, a task lost or counted twice), or a
//! failure (a hung or crashed process).

use serde_json::Value;

/// How a pair ended.
pub enum Verdict {
    /// Exit code 0 and the in-process bytes.
    Identical,
    /// Exit code 3 or 1, naming what it lost (or why it stopped).
    Degraded(String),
    /// A result that differs without saying so, or a task lost or counted twice.
    Lie(String),
    /// A break of the every-tick check, a hung or crashed process, an in-process run that
    /// failed.
    Failed(String),
}

impl Verdict {
    pub fn bad(&self) -> bool {
        matches!(self, Verdict::Lie(_) | Verdict::Failed(_))
    }
}

/// What one `hgmp run` left.
pub struct Out {
    pub code: Option<i32>,
    pub json: Option<String>,
    pub digests: Option<String>,
    pub stderr: String,
}

impl Out {
    /// Its exit and the last line of its standard error.
    pub fn said(&self) -> String {
        let last = self.stderr.lines().rev().find(|l| !l.trim().is_empty());
        format!(
            "exit {:?}: {}",
            self.code,
            last.unwrap_or("(nothing on stderr)")
        )
    }
}

/// Judge the multi-process run against the in-process one.
pub fn judge(ipc: &Out, inproc: &Out) -> Verdict {
    let report: Option<Value> = match ipc.json.as_deref().map(serde_json::from_str) {
        None => None,
        Some(Ok(r)) => Some(r),
        Some(Err(e)) => return Verdict::Lie(format!("an unreadable report: {e}")),
    };
    if let Some(r) = &report {
        for key in ["lost", "duplicated", "invariant_breaks"] {
            if r["tasks"][key] != 0 {
                return Verdict::Lie(format!("tasks.{key} = {}", r["tasks"][key]));
            }
        }
        if let Some(name) = unnamed_loss(r) {
            return Verdict::Lie(format!("{name}, not in `degraded` {}", r["degraded"]));
        }
    }
    let first_named = |r: &Value| {
        let d = r["degraded"].as_array().and_then(|d| d.first()?.as_str());
        d.map(str::to_owned)
    };
    match (ipc.code, &report) {
        (Some(0), _) if ipc.json == inproc.json && ipc.digests == inproc.digests => {
            Verdict::Identical
        }
        (Some(0), _) => Verdict::Lie(format!(
            "exit 0 with a result other than in-process ({})",
            first_difference(ipc, inproc)
        )),
        (Some(3), Some(r)) if r["complete"] == true => match first_named(r) {
            Some(named) => Verdict::Degraded(format!("exit 3: {named}")),
            None => Verdict::Lie("exit 3 with nothing in `degraded`".into()),
        },
        (Some(1), Some(r)) if r["complete"] == false => match first_named(r) {
            Some(named) => Verdict::Degraded(format!("exit 1, incomplete: {named}")),
            None => Verdict::Lie("exit 1, incomplete, with nothing in `degraded`".into()),
        },
        (Some(1), None) if !ipc.stderr.trim().is_empty() => {
            Verdict::Degraded(format!("exit 1, no report: {}", ipc.said()))
        }
        (Some(3 | 1), _) => {
            Verdict::Lie(format!("{} and a report that does not say it", ipc.said()))
        }
        _ => Verdict::Failed(ipc.said()),
    }
}

/// The first loss of report `r` that the plan did not make and its `degraded` does not name.
fn unnamed_loss(r: &Value) -> Option<String> {
    let degraded = r["degraded"].as_array()?;
    r["faults"]["detections"].as_array()?.iter().find_map(|d| {
        if d["how"] == "plan" {
            return None;
        }
        let name = format!("{} lost in tick {}", d["agent"].as_str()?, d["tick"]);
        let named = degraded
            .iter()
            .any(|l| l.as_str().is_some_and(|l| l.starts_with(&name)));
        (!named).then_some(name)
    })
}

/// Where two runs differ first: the digest line, or the report.
fn first_difference(a: &Out, b: &Out) -> String {
    let (da, db) = (
        a.digests.as_deref().unwrap_or(""),
        b.digests.as_deref().unwrap_or(""),
    );
    match da.lines().zip(db.lines()).position(|(x, y)| x != y) {
        Some(line) => format!("the digests differ first at line {line}"),
        None if da != db => "the digests differ in length".into(),
        None => "the reports differ".into(),
    }
}
