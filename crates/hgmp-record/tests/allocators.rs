//! Recordings of every allocator re-simulate and verify; a user's allocator's recording verifies
//! with the registry that has it, and without it is a typed error that names the allocator.

use hgmp_engine::alloc::Registry;
use hgmp_model::params::{Allocator, Params};
use hgmp_model::world::World;
use hgmp_record::capture::{Recorder, header};
use hgmp_record::draw::{self, Style};
use hgmp_record::replay::{verify, verify_in};
use hgmp_record::{RecordError, Recording, Writer};

fn mission(allocator: Allocator) -> Params {
    let mut p = Params::paper();
    p.allocator = allocator;
    p.seed = 3;
    p.iterations = 200;
    p.comms.loss = 0.1;
    p
}

fn record(p: &Params, registry: &Registry) -> Recording {
    let world = World::new(p).expect("a world");
    let w = Writer::new(Vec::new(), &header(p, world.agents(), "inproc")).expect("a header");
    let mut rec = Recorder::new(w);
    let report =
        hgmp_engine::run_inproc_observed_in(p, registry, |w| rec.tick(w)).expect("a mission");
    Recording::read(&rec.finish(p, &report).expect("the end")).expect("readable")
}

#[test]
fn every_built_in_allocator_verifies() {
    for a in Allocator::BUILT_IN {
        let rec = record(&mission(a.clone()), &Registry::built_in());
        let v = verify(&rec).unwrap();
        assert!(
            v.ok() && v.report_matches == Some(true),
            "{}: {v:?}",
            a.name()
        );
        assert_eq!(v.ticks, 200, "{}", a.name());
    }
}

#[test]
fn a_user_allocator_verifies_with_its_registry_only() {
    let mut reg = Registry::built_in();
    reg.register("mine", |s| Box::new(hgmp_model::cbba::Cbba::new(s)))
        .unwrap();
    let rec = record(&mission(Allocator::Own("mine".into())), &reg);
    let v = verify_in(&rec, &reg).unwrap();
    assert!(v.ok() && v.report_matches == Some(true), "{v:?}");
    match verify(&rec) {
        Err(e @ RecordError::Allocator { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("\"mine\"") && text.contains("greedy"),
                "{text}"
            );
        }
        other => panic!("expected the allocator's error, got {other:?}"),
    }
    // Drawing re-simulates too: with the registry it draws, without it the same error.
    let s = Style {
        scale: 1,
        every: 50,
        ..Style::default()
    };
    let mut out = Vec::new();
    assert_eq!(draw::gif_in(&rec, &s, &reg, &mut out).unwrap(), 4);
    assert!(matches!(
        draw::png(&rec, 10, &s, Vec::new()),
        Err(RecordError::Allocator { .. })
    ));
}
