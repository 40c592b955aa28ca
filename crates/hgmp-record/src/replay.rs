//! Replay: run the recorded mission again in this process from the header (same config, same
//! seed, hence the same mission), playing what the recording says happened to its agents at
//! each tick (faults planned or not, losses, rejoins), and compare it with the recording tick by
//! tick.

use crate::error::RecordError;
use crate::format::{COMMS_ON_EVERY_NETWORK, EventRec, Frame};
use crate::reader::Recording;
use crate::{capture, compare};
use hgmp_engine::alloc::Registry;
use hgmp_engine::inproc::InProc;
use hgmp_engine::playbook::Playbook;
use hgmp_model::metrics::Report;
use hgmp_model::world::World;

/// The first tick whose recorded frame is not the re-simulated one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mismatch {
    pub tick: u32,
    /// The recorded frame's digest.
    pub recorded: u64,
    /// The re-simulated world's digest (0: the re-simulation had ended).
    pub replayed: u64,
    /// The first field that differs and both values: `agents[2].tile: recorded 5,
    /// re-simulated 7`.
    pub what: String,
}

/// What a verification found.
#[derive(Clone, Debug, PartialEq)]
pub struct Verified {
    /// Ticks compared (every frame of the recording).
    pub ticks: u32,
    pub first_mismatch: Option<Mismatch>,
    /// Whether the re-simulated report is byte for byte the recorded one, but for its
    /// `degraded` lines (a re-simulation plays what happened as planned), if the recording
    /// has any (None: the recording has no end record).
    pub report_matches: Option<bool>,
    /// Where the re-simulated report first differs from the recorded one, and both values
    /// (`mission.gathered: recorded 41, re-simulated 40`), when it does.
    pub report_difference: Option<String>,
    /// The first tick from which a re-simulation cannot follow the mission for sure: an agent
    /// missed a phase deadline there (what it did late is not in the recording), or a
    /// recording of format 2 or 3 lost an agent (it does not say where in the tick).
    pub untrusted_from: Option<u32>,
}

impl Verified {
    pub fn ok(&self) -> bool {
        self.first_mismatch.is_none() && self.report_matches != Some(false)
    }
}

/// Run the recording's mission again, calling `on_tick(world, agents, recorded frame)` after
/// every tick that the recording has. Stops after the last recorded frame. Built-in allocators
/// only: a user's allocator's recording needs [`resimulate_in`] with its registry.
pub fn resimulate(
    rec: &Recording,
    on_tick: impl FnMut(&World, &InProc, &Frame),
) -> Result<Report, RecordError> {
    resimulate_in(rec, &Registry::built_in(), on_tick)
}

/// As [`resimulate`], the gatherers' allocators from `registry`; a recording of an allocator
/// it does not have is [`RecordError::Allocator`].
pub fn resimulate_in(
    rec: &Recording,
    registry: &Registry,
    mut on_tick: impl FnMut(&World, &InProc, &Frame),
) -> Result<Report, RecordError> {
    let mut params = rec.params.clone();
    if rec.end.is_none() {
        // A recording cut short: simulate only its ticks. `iterations` decides only when the
        // mission ends (and tau_max in the report, not compared here), never its course.
        params.iterations = (rec.frames.len() as u32).max(1);
    }
    let mut world = World::new(&params).map_err(|e| RecordError::Simulation(e.to_string()))?;
    let agents: Vec<_> = world.agents().collect();
    let script = crate::events::script(&rec.frames, &agents);
    let mut transport =
        InProc::with_registry(&world, registry).map_err(|error| RecordError::Allocator {
            name: rec.params.allocator.name().to_owned(),
            error,
        })?;
    if !script.is_empty() {
        // The world process checks the invariant every tick: its report counts the breaks.
        world.check_every_tick(true);
        transport = transport.playing(Playbook::Script(script));
    }
    hgmp_engine::run_inspected(&mut world, &mut transport, |w, t| {
        if let Some(f) = rec.frames.get(w.tick() as usize - 1) {
            on_tick(w, t, f);
        }
    })
    .map_err(|e| RecordError::Simulation(e.to_string()))
}

/// Re-simulate and check every recorded frame, field by field (the digest is one of them),
/// against the frame of the re-simulated world, and the final report against the recording.
/// Built-in allocators only (a user's: [`verify_in`]).
pub fn verify(rec: &Recording) -> Result<Verified, RecordError> {
    verify_in(rec, &Registry::built_in())
}

/// As [`verify`], re-simulating with the allocators of `registry`.
pub fn verify_in(rec: &Recording, registry: &Registry) -> Result<Verified, RecordError> {
    let mut first_mismatch = None;
    let mut ticks = 0;
    let report = resimulate_in(rec, registry, |w, _, f| {
        ticks += 1;
        if first_mismatch.is_some() {
            return;
        }
        if let Some(what) = compare::frames(f, &capture::frame(w)) {
            first_mismatch = Some(Mismatch {
                tick: f.tick,
                recorded: f.digest,
                replayed: w.digest(),
                what,
            });
        }
    })?;
    if (ticks as usize) < rec.frames.len() && first_mismatch.is_none() {
        // The re-simulation ended early (a non-perpetual mission gathered everything sooner).
        let f = &rec.frames[ticks as usize];
        first_mismatch = Some(Mismatch {
            tick: f.tick,
            recorded: f.digest,
            replayed: 0,
            what: format!("the re-simulated mission ended after {ticks} ticks"),
        });
    }
    let report = as_its_format_holds(rec, report);
    let replayed = hgmp_engine::output::to_json(&rec.params, &report);
    let report_matches = rec
        .end
        .as_ref()
        .map(|e| replayed == e.report_json || replayed == without_degraded(rec, &e.report_json));
    let report_difference = match (&rec.end, report_matches) {
        (Some(e), Some(false)) => Some(first_difference(
            &without_degraded(rec, &e.report_json),
            &replayed,
        )),
        _ => None,
    };
    Ok(Verified {
        ticks,
        first_mismatch,
        report_matches,
        report_difference,
        untrusted_from: untrusted_from(rec),
    })
}

/// The re-simulated `report` as the recording's format holds it: one older than
/// [`COMMS_ON_EVERY_NETWORK`] was written when a perfect network counted no messages, so its
/// report has no `comms` section there (the mission is the same; only the count is new).
fn as_its_format_holds(rec: &Recording, mut report: Report) -> Report {
    if rec.header.format_version < COMMS_ON_EVERY_NETWORK && rec.params.comms.is_perfect() {
        report.mission.comms = None;
    }
    report
}

/// The recorded report without its `degraded` lines (written again as `--json` writes it).
/// The recorded report as a re-simulation can give it: without its `degraded` lines, and
/// without the messages that the runtime refused outside the model (a frame in flight from a
/// dead process, a hostile sender), which its `N invalid messages were refused: ...` line
/// counts and the recording cannot play again.
fn without_degraded(rec: &Recording, json: &str) -> String {
    match hgmp_engine::output::from_json(json) {
        Ok(mut r) => {
            let outside: u32 = r.degraded.iter().filter_map(|l| refused_outside(l)).sum();
            r.mission.invalid_messages = r.mission.invalid_messages.saturating_sub(outside);
            r.degraded.clear();
            hgmp_engine::output::to_json(&rec.params, &r)
        }
        Err(_) => String::new(),
    }
}

/// The count of a `degraded` line `N invalid message(s) was/were refused: ...`.
fn refused_outside(line: &str) -> Option<u32> {
    let (n, rest) = line.split_once(' ')?;
    let said = rest.starts_with("invalid message was refused: ")
        || rest.starts_with("invalid messages were refused: ");
    said.then(|| n.parse().ok()).flatten()
}

/// The first place where two reports' JSON differ (depth first, keys in name order), with
/// both values: what a user needs to see why a recording's report does not verify.
fn first_difference(recorded: &str, replayed: &str) -> String {
    use serde_json::Value;
    fn walk(path: &str, a: &Value, b: &Value) -> Option<String> {
        let at = |k: &str| {
            if path.is_empty() {
                k.to_owned()
            } else {
                format!("{path}.{k}")
            }
        };
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let keys = x.keys().chain(y.keys().filter(|k| !x.contains_key(*k)));
                keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => walk(&at(k), u, v),
                    (u, v) => {
                        let shown =
                            |x: Option<&Value>| x.map_or("nothing".into(), Value::to_string);
                        Some(format!(
                            "{}: recorded {}, re-simulated {}",
                            at(k),
                            shown(u),
                            shown(v)
                        ))
                    }
                })
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
                .iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (u, v))| walk(&format!("{path}[{i}]"), u, v)),
            _ if a == b => None,
            _ => Some(format!("{path}: recorded {a}, re-simulated {b}")),
        }
    }
    match (
        serde_json::from_str::<Value>(recorded),
        serde_json::from_str::<Value>(replayed),
    ) {
        (Ok(a), Ok(b)) => walk("", &a, &b).unwrap_or_else(|| "its text".into()),
        _ => "the recorded report is not readable".into(),
    }
}

/// See [`Verified::untrusted_from`].
pub fn untrusted_from(rec: &Recording) -> Option<u32> {
    let old = rec.header.format_version < 4;
    rec.frames
        .iter()
        .find(|f| {
            (old && !f.lost.is_empty())
                || f.events
                    .iter()
                    .any(|e| matches!(e, EventRec::Missed { .. }))
        })
        .map(|f| f.tick)
}

#[cfg(test)]
mod tests {
    use super::first_difference;

    #[test]
    fn the_refusals_outside_the_model_are_read_from_their_line() {
        use super::refused_outside;
        let one = "1 invalid message was refused: 1 from gatherer:1's process (late, out of turn \
                   or malformed)";
        assert_eq!(refused_outside(one), Some(1));
        let many =
            "51029 invalid messages were refused: 50059 refused by the bridge to other hosts";
        assert_eq!(refused_outside(many), Some(51029));
        for other in [
            "gatherer:1 lost in tick 152: its process exited; back in tick 187 (rejoin)",
            "x invalid messages were refused: ",
            "",
        ] {
            assert_eq!(refused_outside(other), None, "{other}");
        }
    }

    #[test]
    fn the_first_difference_of_two_reports_is_named_with_both_values() {
        let a = r#"{"mission":{"ticks":10,"comms":{"sent":4}},"agents":[{"id":0},{"id":1,"cost":2.5}]}"#;
        let b = r#"{"mission":{"ticks":10,"comms":{"sent":5}},"agents":[{"id":0},{"id":1,"cost":2.5}]}"#;
        assert_eq!(
            first_difference(a, b),
            "mission.comms.sent: recorded 4, re-simulated 5"
        );
        let c = r#"{"mission":{"ticks":10,"comms":{"sent":4}},"agents":[{"id":0},{"id":1,"cost":3.0}]}"#;
        assert_eq!(
            first_difference(a, c),
            "agents[1].cost: recorded 2.5, re-simulated 3.0"
        );
        let d = r#"{"mission":{"ticks":10},"agents":[{"id":0},{"id":1,"cost":2.5}]}"#;
        assert_eq!(
            first_difference(a, d),
            r#"mission.comms: recorded {"sent":4}, re-simulated nothing"#
        );
        let e = r#"{"mission":{"ticks":10,"comms":{"sent":4}},"agents":[]}"#;
        assert!(first_difference(a, e).starts_with("agents: recorded [{"));
        assert!(first_difference(a, "{").contains("not readable"));
    }
}
