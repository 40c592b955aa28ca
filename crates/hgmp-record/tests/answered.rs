//! A gatherer lost mid-negotiation (`TickEvent::Answered` before its `Lost`): in-process it
//! answers the named hunter the first `requests` of its requests of that tick and none after,
//! as the process answered before it died; and the recording re-simulates to the same report.

use hgmp_engine::inproc::InProc;
use hgmp_engine::playbook::{Playbook, Script};
use hgmp_model::comms::Kind;
use hgmp_model::faults::Cut;
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::{Noticed, TickEvent, World};
use hgmp_record::capture::{Recorder, header};
use hgmp_record::format::EventRec;
use hgmp_record::{Recording, Writer};
use std::path::Path;

/// One hunter and one gatherer: every answer the hunter gets is the gatherer's.
fn params(iterations: u32) -> Params {
    let o: Vec<String> = [
        "grid.width=24",
        "grid.height=20",
        "tasks.count=10",
        "agents.hunters=1",
        "agents.gatherers=1",
        "mission.seed=3",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("mission.iterations={iterations}")])
    .collect();
    hgmp_config::parse("", Path::new("."), &o).expect("a valid test config")
}

/// What a mission gave: its recording, its report, every tick's digest, and after every tick
/// the answers the hunter got in it (messages that reached it while it waited, but the
/// gatherer's readiness of phase 3).
struct Run {
    bytes: Vec<u8>,
    report: Report,
    digests: Vec<u64>,
    answers: Vec<u32>,
}

fn run(p: &Params, script: Option<Script>) -> Run {
    let mut world = World::new(p).expect("a world");
    let w = Writer::new(Vec::new(), &header(p, world.agents(), "ipc")).expect("a header");
    let mut rec = Recorder::new(w);
    let mut transport = InProc::new(&world);
    if let Some(s) = script {
        transport = transport.playing(Playbook::Script(s));
    }
    let (mut digests, mut answers) = (Vec::new(), Vec::new());
    let report = hgmp_engine::run_inspected(&mut world, &mut transport, |w, t| {
        rec.tick(w);
        digests.push(w.digest());
        let tally = t.agents()[0].link().expect("the hunter's link").tally;
        let readiness = tally.kinds[Kind::Readiness as usize].delivered;
        answers.push(tally.kinds.iter().map(|k| k.delivered).sum::<u32>() - readiness);
    })
    .expect("a mission");
    let bytes = rec.finish(p, &report).expect("the end");
    Run {
        bytes,
        report,
        digests,
        answers,
    }
}

/// The gatherer lost in tick `t` at `cut` (its process died), after `answered` (if any): the
/// hunter's requests it answered first.
fn lost_at(t: usize, cut: Cut, answered: Option<u32>) -> Script {
    let (g, h) = (AgentId::gatherer(0), AgentId::hunter(0));
    let mut per_tick = vec![Vec::new(); t + 1];
    if let Some(requests) = answered {
        per_tick[t].push(TickEvent::Answered {
            gatherer: g,
            hunter: h,
            requests,
        });
    }
    per_tick[t].push(TickEvent::Lost {
        agent: g,
        cut,
        noticed: Noticed::DeadNode,
    });
    Script::new(per_tick)
}

#[test]
fn a_gatherer_lost_mid_negotiation_answers_what_it_answered_as_a_process() {
    let plain = run(&params(200), None);
    let t = (5..plain.answers.len())
        .find(|&t| plain.answers[t] >= 2)
        .expect("a tick in which the hunter got two answers or more");
    let p = params(t as u32 + 3);
    let none = run(&p, Some(lost_at(t, Cut::Negotiate, None)));
    let all = run(&p, Some(lost_at(t, Cut::Move, None)));
    let zero = run(&p, Some(lost_at(t, Cut::Move, Some(0))));
    let one = run(&p, Some(lost_at(t, Cut::Move, Some(1))));
    let plenty = run(&p, Some(lost_at(t, Cut::Move, Some(u32::MAX))));
    assert_eq!(none.answers[t], 0);
    assert_eq!(all.answers[t], plain.answers[t]);
    // Hand-counted: the first request of the tick is answered (one message reaches the
    // hunter), the second is not.
    assert_eq!(one.answers[t], 1);
    assert_eq!(zero.answers[t], 0);
    // No answer allowed is a loss before the negotiation; an allowance it never uses up is
    // none at all.
    assert_eq!(zero.digests, none.digests);
    assert_eq!(zero.report, none.report);
    assert_eq!(plenty.digests, all.digests);
    assert_eq!(plenty.report, all.report);
    assert_eq!(plenty.answers, all.answers);
    assert_ne!(one.answers, all.answers);
    // The recording says it, and re-simulates to the same frames and report.
    let rec = Recording::read(&one.bytes).expect("a readable recording");
    let events = &rec.frames[t].events;
    assert!(
        matches!(events.first(), Some(EventRec::Answered { requests: 1, .. })),
        "{events:?}"
    );
    assert!(matches!(
        events.get(1),
        Some(EventRec::Lost { phase: 5, .. })
    ));
    let v = hgmp_record::replay::verify(&rec).expect("a replay");
    assert!(v.ok() && v.report_matches == Some(true), "{v:?}");
    assert_eq!(v.untrusted_from, None);
}
