//! The bridge process's link to the `hgmp` that starts it, without a network: what it says on
//! its standard output (up, or why it failed, as `hgmp_shm::BridgeSays` records), its exit
//! codes, and that it dies with its parent. The bridges at work across two hosts are
//! `bin/hgmp/tests/hosts*.rs`.

use hgmp_shm::BridgeSays;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bridge(rt: &std::path::Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hgmp-bridge"));
    c.env("HGMP_RUNTIME_DIR", rt).env_remove("RUST_LOG");
    c
}

/// Every record of `o`'s standard output.
fn records(o: &Output) -> Vec<BridgeSays> {
    let mut rd = o.stdout.as_slice();
    let mut out = Vec::new();
    while let Some(r) = BridgeSays::read_from(&mut rd).expect("records") {
        out.push(r);
    }
    out
}

fn me() -> String {
    std::process::id().to_string()
}

#[test]
fn bad_input_by_hand_is_exit_2_with_a_message_and_no_records() {
    let rt = tempfile::tempdir().unwrap();
    let o = bridge(rt.path())
        .args(["agents", "--mission", "m1", "--local", "pilot:1"])
        .args(["--connect", "tcp/127.0.0.1:1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("error: --local `pilot:1`"), "{err}");
    assert!(o.stdout.is_empty());
    let o = bridge(rt.path())
        .args(["world", "--mission", "-x", "--remote", "gatherer:1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let o = bridge(rt.path())
        .args(["agents", "--mission", "m1", "--local", "hunter:0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("needs --connect"), "{err}");
}

#[test]
fn under_its_parent_a_failure_is_a_record_and_its_exit_code() {
    let rt = tempfile::tempdir().unwrap();
    let conf = rt.path().join("z.json5");
    std::fs::write(&conf, "{ mode: 12 ").unwrap();
    let o = bridge(rt.path())
        .args(["world", "--mission", "m2", "--remote", "gatherer:1"])
        .arg("--zenoh-config")
        .arg(&conf)
        .args(["--parent", &me()])
        .stdin(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    match records(&o).as_slice() {
        [BridgeSays::Failed { input: true, why }] => {
            assert!(why.contains("z.json5"), "{why}")
        }
        r => panic!("one failure of the input: {r:?}"),
    }
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("error:"),
        "the parent says it, not the bridge: {o:?}"
    );
}

#[test]
fn a_world_side_without_its_world_is_up_then_fails_naming_the_mission() {
    let rt = tempfile::tempdir().unwrap();
    let o = bridge(rt.path())
        .args(["world", "--mission", "m3", "--remote", "gatherer:1"])
        .args(["--listen", "tcp/127.0.0.1:0", "--join-timeout-ms", "300"])
        .args(["--parent", &me()])
        .stdin(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    match records(&o).as_slice() {
        [BridgeSays::Up, BridgeSays::Failed { input: false, why }] => {
            assert!(why.contains("m3"), "{why}")
        }
        r => panic!("up, then a failure of the run: {r:?}"),
    }
}

#[test]
fn it_is_not_started_for_a_parent_that_is_not_its_own() {
    let rt = tempfile::tempdir().unwrap();
    let o = bridge(rt.path())
        .args(["agents", "--mission", "m4", "--local", "hunter:0"])
        .args(["--connect", "tcp/127.0.0.1:1", "--parent", "1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(o.stdout.is_empty());
}

fn alive(pid: u32) -> bool {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Gone, or a zombie waiting for its reaper.
    !stat.is_empty()
        && stat
            .rsplit(") ")
            .next()
            .is_some_and(|s| !s.starts_with('Z'))
}

#[test]
fn it_dies_with_its_parent() {
    let rt = tempfile::tempdir().unwrap();
    let pidfile = rt.path().join("bridge.pid");
    // The parent: a shell that starts the bridge (which waits a minute for a world's host
    // that is not there) and waits for it; killed, its bridge must go at once.
    let script = format!(
        "\"$B\" agents --mission m5 --local hunter:0 --connect tcp/127.0.0.1:1 \
         --join-timeout-ms 60000 --parent $$ </dev/null >/dev/null 2>&1 & echo $! > {}; wait",
        pidfile.display()
    );
    let mut sh = Command::new("sh")
        .args(["-c", &script])
        .env("B", env!("CARGO_BIN_EXE_hgmp-bridge"))
        .env("HGMP_RUNTIME_DIR", rt.path())
        .spawn()
        .unwrap();
    let end = Instant::now() + Duration::from_secs(30);
    let pid: u32 = loop {
        if let Some(p) = std::fs::read_to_string(&pidfile)
            .ok()
            .and_then(|t| t.trim().parse().ok())
        {
            break p;
        }
        assert!(Instant::now() < end, "no bridge started");
        std::thread::sleep(Duration::from_millis(20));
    };
    std::thread::sleep(Duration::from_millis(300));
    assert!(alive(pid), "the bridge waits for the world's host");
    sh.kill().unwrap();
    sh.wait().unwrap();
    let end = Instant::now() + Duration::from_secs(10);
    while alive(pid) {
        assert!(Instant::now() < end, "the bridge outlived its parent");
        std::thread::sleep(Duration::from_millis(20));
    }
}
