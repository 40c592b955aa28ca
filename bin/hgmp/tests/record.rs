//! Recordings, replays and the live view through the real binary: `hgmp run --record` in both
//! transports, `hgmp replay --verify / --summary / --gif / --png-tick`, a recording of a killed
//! mission, bad recordings, and `hgmp watch` attached to a running mission.

mod support;

use hgmp_record::Recording;
use std::process::Stdio;
use std::time::{Duration, Instant};
use support::{Mission, watchdog};

const T: Duration = Duration::from_secs(120);

fn ok(o: &std::process::Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what}: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Record the mission of `args` with `transport`; the recording's path and the JSON report.
fn record(m: &Mission, transport: &str, args: &[&str], file: &str) -> (std::path::PathBuf, String) {
    let (rec, json) = (m.path(file), m.path(&format!("{file}.json")));
    let mut c = m.hgmp();
    c.args(["run", "-q", "--transport", transport, "--mission", &m.name])
        .args(args)
        .arg("--record")
        .arg(&rec)
        .arg("--json")
        .arg(&json);
    ok(&watchdog(c, T), &format!("{transport} {args:?}"));
    (rec, std::fs::read_to_string(json).expect("a report"))
}

fn replay(m: &Mission, args: &[&str]) -> std::process::Output {
    let mut c = m.hgmp();
    c.arg("replay").args(args);
    watchdog(c, T)
}

#[test]
fn recordings_of_both_transports_verify_against_each_other() {
    let m = Mission::new("rec-both");
    let cases: &[(&str, &[&str])] = &[
        ("config/paper.toml", &["--seed", "0"]),
        (
            "config/paper.toml",
            &["--seed", "11", "--set", "mission.iterations=400"],
        ),
        (
            "config/obstacles.toml",
            &["--seed", "2", "--set", "mission.iterations=300"],
        ),
        (
            "config/single-type.toml",
            &["--seed", "5", "--set", "mission.iterations=300"],
        ),
        // An imperfect network (SPEC section 12): conversations over ticks, the notary.
        (
            "config/paper.toml",
            &[
                "--seed",
                "4",
                "--set",
                "mission.iterations=400",
                "--set",
                "comms.latency_to_hunter=2",
                "--set",
                "comms.loss=0.1",
                "--set",
                "comms.range=40",
            ],
        ),
    ];
    for (i, (config, extra)) in cases.iter().enumerate() {
        let mut args = vec!["--config", config];
        args.extend_from_slice(extra);
        let (a, json_a) = record(&m, "inproc", &args, &format!("in{i}.hgr"));
        let (b, json_b) = record(&m, "ipc", &args, &format!("ipc{i}.hgr"));
        assert_eq!(json_a, json_b, "{args:?}: the two transports' reports");
        let (ra, rb) = (
            Recording::read_file(&a).expect("inproc recording"),
            Recording::read_file(&b).expect("ipc recording"),
        );
        assert_eq!(ra.header.transport, "inproc");
        assert_eq!(rb.header.transport, "ipc");
        assert_eq!(ra.params, rb.params);
        // Frame for frame the same mission, whichever transport ran it.
        assert_eq!(ra.frames, rb.frames, "{args:?}");
        assert_eq!(ra.end, rb.end);
        for f in [&a, &b] {
            let out = ok(
                &replay(&m, &["--verify", f.to_str().unwrap()]),
                "replay --verify",
            );
            assert!(
                out.contains(&format!("verified: {} ticks match", ra.frames.len()))
                    && out.contains("and so does the report"),
                "{out}"
            );
        }
        // `--json` gives back the run's report, byte for byte.
        let j = m.path("replayed.json");
        ok(
            &replay(&m, &[b.to_str().unwrap(), "--json", j.to_str().unwrap()]),
            "replay --json",
        );
        assert_eq!(std::fs::read_to_string(&j).unwrap(), json_a);
    }
    m.assert_clean();
}

#[test]
fn summary_prints_the_recorded_report_without_re_simulating() {
    let m = Mission::new("rec-summary");
    let (rec, _) = record(
        &m,
        "inproc",
        &["--config", "config/paper.toml", "--seed", "3"],
        "s.hgr",
    );
    let mut c2 = m.hgmp();
    c2.args([
        "run",
        "--transport",
        "inproc",
        "--config",
        "config/paper.toml",
        "--seed",
        "3",
    ]);
    let run_summary = ok(&watchdog(c2, T), "run");
    let out = ok(
        &replay(&m, &["--summary", rec.to_str().unwrap()]),
        "replay --summary",
    );
    let head = format!(
        "recording: format {}, protocol {}",
        hgmp_record::format::FORMAT_VERSION,
        hgmp_model::wire::PROTOCOL_VERSION
    );
    assert!(out.starts_with(&head), "{out}");
    assert!(
        out.contains("seed 3, 1000 of 1000 ticks, complete"),
        "{out}"
    );
    assert!(out.ends_with(&run_summary), "{out}\n---\n{run_summary}");
}

#[test]
fn a_killed_mission_leaves_a_recording_readable_to_its_last_tick() {
    let m = Mission::new("rec-killed");
    let rec = m.path("killed.hgr");
    let mut c = m.hgmp();
    c.args([
        "run",
        "-q",
        "--mission",
        &m.name,
        "--config",
        "config/paper.toml",
    ])
    .args(["--set", "mission.iterations=100000", "--pace-ms", "2"])
    .arg("--record")
    .arg(&rec)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    let launcher = c.spawn().expect("hgmp run starts");
    // Wait for some ticks on disk, then kill the world process with SIGKILL.
    let end = Instant::now() + T;
    while std::fs::metadata(&rec).map_or(0, |m| m.len()) < 40_000 {
        assert!(Instant::now() < end, "the recording does not grow");
        std::thread::sleep(Duration::from_millis(20));
    }
    let file = m.path("rt").join(&m.name).join("mission.json");
    let mission: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file).expect("the mission file")).unwrap();
    let pid = mission["world_pid"].as_u64().expect("the world's pid");
    let killed = std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let out = support::wait_with_watchdog(launcher, T);
    assert!(!out.status.success(), "the mission lost its world");
    let r = Recording::read_file(&rec).expect("a killed mission's recording reads");
    assert!(r.end.is_none());
    assert!(r.frames.len() >= 50, "{} frames", r.frames.len());
    assert!(
        r.cut_short
            .as_deref()
            .unwrap()
            .contains("without its end record")
    );
    // What it has matches; but it is not the mission: not exit code 0.
    let o = replay(&m, &["--verify", rec.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "verify of a cut recording: {err}");
    assert!(
        err.contains(&format!(
            "the recording is cut short: {} of 100000 ticks verified",
            r.frames.len()
        )),
        "{err}"
    );
    let o = ok(
        &replay(&m, &["--summary", rec.to_str().unwrap()]),
        "summary",
    );
    assert!(o.contains("at the last recorded tick"), "{o}");
    m.assert_clean();
}

#[test]
fn bad_recordings_are_input_errors_that_say_what_is_wrong() {
    let m = Mission::new("rec-bad");
    let (rec, _) = record(
        &m,
        "inproc",
        &[
            "--config",
            "config/paper.toml",
            "--set",
            "mission.iterations=50",
        ],
        "b.hgr",
    );
    let bytes = std::fs::read(&rec).unwrap();
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"not a recording at all".to_vec(), "not an HGMP recording"),
        (bytes[..10].to_vec(), "ends inside its header"),
        (
            {
                let mut b = bytes.clone();
                let i = b.len() - 100;
                b[i] ^= 0xff;
                b
            },
            "corrupt",
        ),
    ];
    for (i, (b, want)) in cases.into_iter().enumerate() {
        let p = m.path(&format!("bad{i}.hgr"));
        std::fs::write(&p, b).unwrap();
        let o = replay(&m, &["--verify", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "case {i}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want) && err.contains("bad"), "case {i}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = replay(
        &m,
        &[
            "--png-tick",
            "50",
            m.path("x.png").to_str().unwrap(),
            rec.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("tick 50 is not in the recording"));
}

#[test]
fn replay_draws_a_gif_and_a_png() {
    let m = Mission::new("rec-gif");
    let (rec, _) = record(
        &m,
        "inproc",
        &[
            "--config",
            "config/obstacles.toml",
            "--set",
            "mission.iterations=200",
        ],
        "g.hgr",
    );
    let gif = m.path("m.gif");
    let out = ok(
        &replay(
            &m,
            &[
                rec.to_str().unwrap(),
                "--gif",
                gif.to_str().unwrap(),
                "--every",
                "20",
                "--scale",
                "3",
            ],
        ),
        "gif",
    );
    // config/maps/warehouse.map is 100x100: at scale 3, 300 pixels and the margins, as wide as
    // the legend needs; caption, margins, grid and legend high.
    assert!(out.contains("10 frames, 564x360 pixels"), "{out}");
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    let png = m.path("t.png");
    let out = ok(
        &replay(
            &m,
            &[
                rec.to_str().unwrap(),
                "--png-tick",
                "150",
                png.to_str().unwrap(),
            ],
        ),
        "png",
    );
    assert!(out.contains("tick 150"), "{out}");
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn replay_draws_the_messages_of_an_imperfect_network() {
    let m = Mission::new("rec-gif-comms");
    let (rec, _) = record(
        &m,
        "inproc",
        &[
            "--set",
            "mission.iterations=120",
            "--set",
            "grid.width=40",
            "--set",
            "grid.height=40",
            "--set",
            "comms.latency_to_hunter=2",
            "--set",
            "comms.latency_to_gatherer=1",
            "--set",
            "comms.loss=0.2",
            "--set",
            "comms.range=20",
        ],
        "c.hgr",
    );
    let gif = m.path("c.gif");
    let out = ok(
        &replay(
            &m,
            &[
                rec.to_str().unwrap(),
                "--gif",
                gif.to_str().unwrap(),
                "--every",
                "7",
                "--scale",
                "4",
            ],
        ),
        "gif",
    );
    // 40x40 at scale 4 is narrower than the legend; the legend has a row of messages (16 px).
    assert!(out.contains("18 frames, 564x238 pixels"), "{out}");
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let bytes = std::fs::read(&gif).unwrap();
    let mut d = opts.read_info(&bytes[..]).expect("a decodable gif");
    assert_eq!((d.width(), d.height()), (564, 238));
    let mut frames = 0;
    while d.read_next_frame().expect("a frame").is_some() {
        frames += 1;
    }
    assert_eq!(frames, 18);
    // Without messages: the picture of a perfect network's size.
    let plain = m.path("plain.gif");
    let out = ok(
        &replay(
            &m,
            &[
                rec.to_str().unwrap(),
                "--gif",
                plain.to_str().unwrap(),
                "--every",
                "7",
                "--scale",
                "4",
                "--no-messages",
            ],
        ),
        "gif without messages",
    );
    assert!(out.contains("18 frames, 564x222 pixels"), "{out}");
}

#[test]
fn watching_a_mission_does_not_change_its_result() {
    let m = Mission::new("watch");
    let args = [
        "--config",
        "config/paper.toml",
        "--seed",
        "4",
        "--set",
        "mission.iterations=400",
    ];
    let (_, unwatched) = record(&m, "inproc", &args, "u.hgr");
    let json = m.path("watched.json");
    let mut c = m.hgmp();
    c.args(["run", "-q", "--mission", &m.name, "--pace-ms", "3"])
        .args(args)
        .arg("--json")
        .arg(&json)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let launcher = c.spawn().expect("hgmp run starts");
    // One watcher leaves early, one stays to the end.
    let watcher = |extra: &[&str]| {
        let mut w = m.hgmp();
        w.args(["watch", "--mission", &m.name, "--headless", "140x40"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        w.spawn().expect("hgmp watch starts")
    };
    let early = watcher(&["--frames", "20"]);
    let full = watcher(&[]);
    let early = support::wait_with_watchdog(early, T);
    let full = support::wait_with_watchdog(full, T);
    let run = support::wait_with_watchdog(launcher, T);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&json).unwrap(),
        unwatched,
        "a watched mission gives the report of an unwatched one"
    );
    let early = ok(&early, "early watcher");
    assert!(early.contains(&format!("mission {}", m.name)), "{early}");
    // A headless screen has no keys to offer (issue 15).
    assert!(early.lines().any(|l| l.trim() == "live"), "{early}");
    assert!(!early.contains("q quits"), "{early}");
    let full = ok(&full, "full watcher");
    assert!(full.contains("mission finished"), "{full}");
    assert!(full.contains("tick 399 of 400"), "{full}");
    for w in [
        "hunter",
        "gatherer",
        " board ",
        "recent agreements",
        "faults",
        "ticks/s",
    ] {
        assert!(full.contains(w), "{w} missing:\n{full}");
    }
    m.assert_clean();
}
