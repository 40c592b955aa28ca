//! Every allocator through the command line: what `hgmp` refuses (exit 2, naming what is wrong)
//! and what a user's allocator's recording needs to replay.

mod support;

use std::process::Output;
use std::time::Duration;
use support::{Mission, watchdog};

const T: Duration = Duration::from_secs(120);

fn hgmp(m: &Mission, args: &[&str]) -> Output {
    let mut c = m.hgmp();
    c.args(args);
    watchdog(c, T)
}

/// Exit 2 and every needle in standard error.
fn refused(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for n in needles {
        assert!(err.contains(n), "{err}\ndoes not contain\n{n}");
    }
}

#[test]
fn allocators_the_mission_cannot_use_are_refused() {
    let m = Mission::new("alloc-refused");
    // The single-type scheme has nothing to allocate.
    let o = hgmp(
        &m,
        &[
            "run",
            "--set",
            "scheme=\"single-type\"",
            "--set",
            "allocator=\"ssi\"",
        ],
    );
    refused(
        &o,
        &["`allocator` = \"ssi\" needs scheme = \"hunter-gatherer\""],
    );
    // The name for the key.
    let o = hgmp(
        &m,
        &[
            "validate",
            "config/paper.toml",
            "--set",
            "scheme.allocator=\"cbba\"",
        ],
    );
    refused(
        &o,
        &["`scheme.allocator` is not a key: use the key `allocator`"],
    );
    m.assert_clean();
}

#[test]
fn plain_hgmp_says_which_allocator_a_recording_needs() {
    use hgmp_engine::alloc::Registry;
    use hgmp_model::params::{Allocator, Params};
    use hgmp_record::capture::{Recorder, header};

    let m = Mission::new("alloc-replay");
    let mut p = Params::paper();
    p.allocator = Allocator::Own("mine".into());
    p.iterations = 30;
    let mut reg = Registry::built_in();
    reg.register("mine", |_| Box::new(hgmp_model::greedy::Greedy))
        .unwrap();
    let path = m.path("mine.hgr");
    let world = hgmp_model::world::World::new(&p).unwrap();
    let writer = hgmp_record::Writer::create(&path, &header(&p, world.agents(), "inproc")).unwrap();
    let mut rec = Recorder::new(writer);
    let report = hgmp_engine::run_inproc_observed_in(&p, &reg, |w| rec.tick(w)).unwrap();
    rec.finish(&p, &report).unwrap();
    let file = path.to_str().unwrap();
    for args in [
        &["replay", "--verify", file][..],
        &[
            "replay",
            file,
            "--png-tick",
            "3",
            m.path("t.png").to_str().unwrap(),
        ][..],
    ] {
        refused(
            &hgmp(&m, args),
            &[
                "recorded with allocator = \"mine\"",
                "no allocator is named \"mine\" here",
                "hgmp::main_with",
                "replay --verify",
            ],
        );
    }
    assert!(!m.path("t.png").exists(), "nothing drawn");
    // The summary needs no re-simulation.
    let o = hgmp(&m, &["replay", "--summary", file]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Run `args` with `transport`, writing its report, digests and recording: their bytes.
fn run_all(m: &Mission, transport: &str, args: &[&str], tag: &str) -> [Vec<u8>; 3] {
    let files = ["json", "digests", "hgr"].map(|ext| m.path(&format!("{tag}-{transport}.{ext}")));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", transport, "--mission", &m.name])
        .args(args)
        .arg("--json")
        .arg(&files[0])
        .arg("--digests")
        .arg(&files[1])
        .arg("--record")
        .arg(&files[2]);
    let o = watchdog(c, T);
    assert!(
        o.status.success(),
        "{transport} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    files.map(|f| std::fs::read(f).expect("an output"))
}

#[test]
fn every_allocator_is_the_same_mission_as_processes_and_verifies() {
    let m = Mission::new("alloc-cli-equiv");
    let imperfect = [
        "--set",
        "comms.latency_to_hunter=1",
        "--set",
        "comms.latency_to_gatherer=1",
        "--set",
        "comms.loss=0.1",
        "--set",
        "comms.range=40",
    ];
    for allocator in ["hunter-gatherer", "greedy", "ssi", "cbba", "central"] {
        for (net, extra) in [("perfect", &[][..]), ("imperfect", &imperfect[..])] {
            let set = format!("allocator=\"{allocator}\"");
            let mut args = vec![
                "--seed",
                "6",
                "--set",
                &set,
                "--set",
                "mission.iterations=300",
            ];
            args.extend_from_slice(extra);
            let tag = format!("{allocator}-{net}");
            let [json_a, dig_a, rec_a] = run_all(&m, "inproc", &args, &tag);
            let [json_b, dig_b, rec_b] = run_all(&m, "ipc", &args, &tag);
            assert!(json_a == json_b, "{tag}: the reports differ");
            assert!(dig_a == dig_b, "{tag}: the digests differ");
            assert_eq!(dig_a.iter().filter(|&&b| b == b'\n').count(), 300, "{tag}");
            let (ra, rb) = (
                hgmp_record::Recording::read(&rec_a).expect("inproc recording"),
                hgmp_record::Recording::read(&rec_b).expect("ipc recording"),
            );
            assert_eq!(ra.params, rb.params, "{tag}");
            assert_eq!(ra.params.allocator.name(), allocator, "{tag}");
            // Frame for frame, and the end: the same mission whichever transport ran it.
            assert!(
                ra.frames == rb.frames,
                "{tag}: the recordings' frames differ"
            );
            assert_eq!(ra.end, rb.end, "{tag}");
            for t in ["inproc", "ipc"] {
                let f = m.path(&format!("{tag}-{t}.hgr"));
                let o = hgmp(&m, &["replay", "--verify", f.to_str().unwrap()]);
                let out = String::from_utf8_lossy(&o.stdout);
                assert!(
                    o.status.success()
                        && out.contains("verified: 300 ticks match")
                        && out.contains("and so does the report"),
                    "{tag} {t}: {out}\n{}",
                    String::from_utf8_lossy(&o.stderr)
                );
            }
            m.assert_clean();
        }
    }
}
