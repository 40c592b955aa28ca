//! A step that came too late: the world process takes no step whose move deadline passed (no
//! tiles, no claim, no message counts), and the re-simulation of its recording takes none
//! either, so that the re-simulated report, message counts included, is the recorded one.

use hgmp_engine::inproc::InProc;
use hgmp_engine::playbook::{Playbook, Script};
use hgmp_model::comms::Tally;
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::{TickEvent, World};
use hgmp_record::capture::{Recorder, header};
use hgmp_record::format::EventRec;
use hgmp_record::{Recording, Writer};
use std::path::Path;

fn params(iterations: u32, network: &[&str]) -> Params {
    let mut o: Vec<String> = [
        "grid.width=24",
        "grid.height=20",
        "tasks.count=10",
        "mission.seed=2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.push(format!("mission.iterations={iterations}"));
    o.extend(network.iter().map(|s| s.to_string()));
    hgmp_config::parse("", Path::new("."), &o).expect("a valid test config")
}

/// What a mission gave: its recording's bytes, its report, and after every tick the first
/// gatherer's tile and its message counts of that tick.
struct Run {
    bytes: Vec<u8>,
    report: Report,
    ticks: Vec<(u32, Tally)>,
}

/// Run the mission of `p` in process, playing `script` if any, and record it.
fn run(p: &Params, script: Option<Script>) -> Run {
    let mut world = World::new(p).expect("a world");
    let g = AgentId::gatherer(0);
    let slot = world.agents().position(|a| a == g).expect("a gatherer");
    let w = Writer::new(Vec::new(), &header(p, world.agents(), "ipc")).expect("a header");
    let mut rec = Recorder::new(w);
    let mut transport = InProc::new(&world);
    if let Some(s) = script {
        transport = transport.playing(Playbook::Script(s));
    }
    let mut ticks = Vec::new();
    let report = hgmp_engine::run_inspected(&mut world, &mut transport, |w, t| {
        rec.tick(w);
        let agent = &t.agents()[slot];
        let tally = agent.link().expect("a gatherer's link").tally;
        let tile = w.position(g).expect("its tile");
        ticks.push((tile, tally));
    })
    .expect("a mission");
    let bytes = rec.finish(p, &report).expect("the end");
    Run {
        bytes,
        report,
        ticks,
    }
}

fn sent(t: &Tally) -> u32 {
    t.kinds.iter().map(|k| k.sent).sum()
}

/// On `network`: the first gatherer's step of a tick in which it moved and sent messages came
/// too late. It stands still in that tick, its messages of the tick are not counted, and the
/// recording re-simulates to the same frames and report.
fn a_late_step_is_not_taken(network: &[&str]) {
    let plain = run(&params(150, network), None);
    let t = (5..plain.ticks.len())
        .find(|&t| plain.ticks[t].0 != plain.ticks[t - 1].0 && sent(&plain.ticks[t].1) > 0)
        .unwrap_or_else(|| panic!("{network:?}: no tick where gatherer 0 moved and talked"));
    // The mission up to that tick, with and without the late step.
    let p = params(t as u32 + 1, network);
    let on_time = run(&p, None);
    let mut per_tick = vec![Vec::new(); t + 1];
    per_tick[t].push(TickEvent::Missed {
        agent: AgentId::gatherer(0),
        phase: 5,
    });
    let late = run(&p, Some(Script::new(per_tick)));
    assert_eq!(late.ticks[t].0, late.ticks[t - 1].0, "it stood still");
    assert_ne!(on_time.ticks[t].0, late.ticks[t].0);
    let count = |r: &Report| r.mission.comms.as_ref().expect("counted").total.sent;
    assert_eq!(
        count(&on_time.report) - count(&late.report),
        sent(&on_time.ticks[t].1),
        "{network:?}: the late step's counts are left out"
    );
    let rec = Recording::read(&late.bytes).expect("a readable recording");
    assert!(
        rec.frames[t]
            .events
            .iter()
            .any(|e| matches!(e, EventRec::Missed { phase: 5, .. })),
        "the recording says which step came late"
    );
    let v = hgmp_record::replay::verify(&rec).expect("a replay");
    assert!(
        v.ok() && v.report_matches == Some(true),
        "{network:?}: {v:?}"
    );
    assert_eq!(v.untrusted_from, Some(t as u32));
}

#[test]
fn a_late_step_is_not_taken_on_the_perfect_network() {
    a_late_step_is_not_taken(&[]);
}

#[test]
fn a_late_step_is_not_taken_on_an_imperfect_network() {
    a_late_step_is_not_taken(&["comms.latency_to_hunter=1", "comms.loss=0.1"]);
}
