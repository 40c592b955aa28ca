//! The live feed read from Python (issue 15): `examples/python/live_summary.py`, with the
//! iceoryx2 Python bindings in a virtual environment this test makes itself
//! (`pip install iceoryx2==0.10.0`), follows a paced mission and prints what the report says.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;
use support::{Mission, repo, wait_with_watchdog};

/// The bindings' version: the iceoryx2 of Cargo.lock.
const ICEORYX2: &str = "iceoryx2==0.10.0";

/// The venv's python with the bindings installed, or why there is none.
fn python() -> Result<PathBuf, String> {
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-iceoryx2");
    let python = venv.join("bin/python");
    let has = |p: &Path| {
        Command::new(p)
            .args(["-c", "import iceoryx2"])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if has(&python) {
        return Ok(python);
    }
    let run = |cmd: &mut Command, what: &str| -> Result<(), String> {
        let o = cmd
            .output()
            .map_err(|e| format!("{what}: cannot start it: {e}"))?;
        if o.status.success() {
            Ok(())
        } else {
            Err(format!(
                "{what}: {}\n{}",
                o.status,
                String::from_utf8_lossy(&o.stderr)
            ))
        }
    };
    run(
        Command::new("python3").args(["-m", "venv"]).arg(&venv),
        "python3 -m venv",
    )?;
    run(
        Command::new(venv.join("bin/pip")).args(["install", "--quiet", ICEORYX2]),
        &format!("pip install {ICEORYX2}"),
    )?;
    if has(&python) {
        Ok(python)
    } else {
        Err(format!("{ICEORYX2} installed, but `import iceoryx2` fails"))
    }
}

#[test]
fn python_reads_tick_gathered_and_eta_t_of_a_running_mission() {
    let python = match python() {
        Ok(p) => p,
        Err(why) => {
            support::unmet(
                "python_reads_tick_gathered_and_eta_t_of_a_running_mission",
                &format!("the iceoryx2 Python wheel cannot be installed: {why}"),
                "it needs python3 with venv and pip (scripts/setup installs python3-venv) and \
                 access to PyPI",
            );
            return;
        }
    };
    let m = Mission::new("python");
    let json = m.path("r.json");
    let mut run = m.hgmp();
    run.args(["run", "--mission", &m.name, "--pace-ms", "10", "--quiet"])
        .args(["--set", "mission.iterations=150", "--seed", "7", "--json"])
        .arg(&json)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mission = run.spawn().expect("hgmp run starts");
    let mut py = Command::new(&python);
    py.arg(repo().join("examples/python/live_summary.py"))
        .arg(&m.name)
        .arg("--runtime-dir")
        .arg(m.dir.path().join("rt"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let reader = py.spawn().expect("python starts");
    let out = wait_with_watchdog(reader, Duration::from_secs(60));
    let o = wait_with_watchdog(mission, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}\n{out:?}");
    let mut lines = text.lines();
    let services = lines.next().unwrap();
    // Every service of the mission, the live feeds among them.
    assert!(
        services.contains(&format!("hgmp/{}/phase", m.name))
            && services.contains(&format!("hgmp/{}/live/summary", m.name)),
        "{services}"
    );
    let ticks: Vec<(u32, u32, String)> = lines
        .map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            assert_eq!((w[0], w[2], w[4]), ("tick", "gathered", "eta_t"), "{l}");
            let tick = w[1].split('/').next().unwrap().parse().unwrap();
            (tick, w[3].parse().unwrap(), w[5].to_string())
        })
        .collect();
    assert!(ticks.len() > 10, "{text}");
    assert!(ticks.windows(2).all(|w| w[0].0 < w[1].0), "{text}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let last = ticks.last().unwrap();
    assert_eq!(last.0, 150);
    assert_eq!(
        u64::from(last.1),
        report["mission"]["gathered"].as_u64().unwrap()
    );
    assert_eq!(
        last.2,
        format!("{:.6}", report["mission"]["eta_t"].as_f64().unwrap())
    );
    m.assert_clean();
}
