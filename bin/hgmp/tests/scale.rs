//! At scale (issue 14): a mission of 201 agent processes (134 hunters + 67 gatherers, the
//! swarm's 2:1 on its 300 x 300 grid) gives the in-process bytes, digests tick by tick and the
//! report. Short (50 ticks), with join, world and phase timeouts far above what 2 busy cores
//! need, so that a slow start or a slow tick never changes the result.

mod support;

use std::time::Duration;
use support::{Mission, both};

#[test]
fn two_hundred_processes_match_inproc() {
    let m = Mission::new("scale200");
    let args = [
        "--config",
        "config/swarm.toml",
        "--seed",
        "7",
        "--set",
        "agents.hunters=134",
        "--set",
        "agents.gatherers=67",
        "--set",
        "mission.iterations=50",
        "--set",
        "runtime.join_timeout_ms=240000",
        "--set",
        "runtime.world_timeout_ms=240000",
        "--set",
        "runtime.phase_deadline_ms=60000",
    ];
    let ((jin, din), (jipc, dipc)) = both(&m, &args, Duration::from_secs(600));
    assert_eq!(din.lines().count(), 50, "in-process: 50 ticks of digests");
    assert_eq!(din.lines().count(), dipc.lines().count(), "tick counts");
    for (t, (a, b)) in din.lines().zip(dipc.lines()).enumerate() {
        assert_eq!(a, b, "digests differ first at line {t}");
    }
    assert!(jin == jipc, "reports differ");
    m.assert_clean();
}
