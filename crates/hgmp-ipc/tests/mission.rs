//! The multi-process runtime's conformance, without the binary: a mission run over
//! [`IpcWorld`] with every agent an [`AgentProcess`] on a thread of this test process (each with
//! its own iceoryx2 node: the config is passed explicitly, never set globally), against the
//! same mission over the in-process engine. Every tick's digest and the report must be the same
//! bytes. Each test has its own mission name and runtime root, and checks that nothing of the
//! mission is left on the machine.

use hgmp_engine::output;
use hgmp_ipc::agent::{AgentProcess, Exit};
use hgmp_ipc::world::IpcWorld;
use hgmp_ipc::{MissionEnv, MissionFile};
use hgmp_model::world::World;
use std::time::Duration;

const JOIN: Duration = Duration::from_secs(30);

/// A mission of this test: its own name and runtime root (removed when dropped).
struct Mission {
    env: MissionEnv,
    _root: tempfile::TempDir,
}

impl Mission {
    fn new(test: &str) -> Self {
        let root = tempfile::tempdir().expect("a temp dir");
        let name = format!("ipc-{test}-{}", std::process::id());
        let env = MissionEnv::in_root(&name, root.path()).expect("a valid name");
        Mission { env, _root: root }
    }
}

impl Drop for Mission {
    fn drop(&mut self) {
        self.env.cleanup();
    }
}

/// What a run gave: its digests (one line a tick) and its report as JSON.
#[derive(Debug, PartialEq)]
struct Outcome {
    digests: String,
    report: String,
}

fn file(name: &str, overrides: &[&str]) -> MissionFile {
    let me = hgmp_shm::ProcId::me();
    MissionFile {
        timings: false,
        name: name.into(),
        config_text: String::new(),
        base_dir: ".".into(),
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        world_pid: me.pid,
        world_start: me.start,
    }
}

fn inproc(overrides: &[&str]) -> Outcome {
    let params = file("inproc", overrides)
        .mission()
        .expect("a mission")
        .params;
    let mut digests = String::new();
    let report = hgmp_engine::run_inproc_observed(&params, |w| {
        digests.push_str(&hgmp_engine::digest_line(w));
    })
    .expect("the in-process run");
    Outcome {
        digests,
        report: output::to_json(&params, &report),
    }
}

/// The world on this thread, each agent on a thread of its own.
fn over_ipc(test: &str, overrides: &[&str]) -> Outcome {
    let m = Mission::new(test);
    let env = &m.env;
    let file = file(&env.name, overrides);
    let mission = file.mission().expect("a mission");
    let mut world = World::new(&mission.params).expect("a world");
    world.check_every_tick(true);
    std::fs::create_dir_all(&env.dir).expect("the runtime directory");
    let rt = mission.runtime;
    let mut transport = IpcWorld::create(
        env,
        &world,
        Duration::from_millis(rt.phase_deadline_ms),
        Duration::from_micros(rt.spin_us),
        rt.fuse_phases,
    )
    .expect("the world's services");
    env.write_mission(&file).expect("the mission file");
    let agents: Vec<_> = mission
        .params
        .agents()
        .into_iter()
        .map(|id| {
            let env = env.clone();
            let t = std::thread::Builder::new().name(id.to_string());
            let run = move || AgentProcess::join_env(env, id, JOIN).and_then(AgentProcess::run);
            (id, t.spawn(run).expect("an agent thread"))
        })
        .collect();
    transport.wait_for_joins(JOIN).expect("every agent joins");
    transport.start().expect("the start");
    let mut digests = String::new();
    let report = hgmp_engine::run(&mut world, &mut transport, |w| {
        digests.push_str(&hgmp_engine::digest_line(w));
    })
    .expect("the mission over iceoryx2");
    for (id, t) in agents {
        let exit = t.join().expect("the agent thread");
        assert_eq!(exit.expect("the agent's run"), Exit::Finished, "{id}");
    }
    assert!(transport.roster().misses.is_empty(), "missed deadlines");
    assert!(transport.roster().losses.is_empty(), "lost agents");
    transport.wait_for_agents_to_leave(Duration::from_secs(2));
    drop(transport);
    env.cleanup();
    let left = env.leftovers();
    assert!(left.is_empty(), "mission {} left: {left:?}", env.name);
    Outcome {
        digests,
        report: output::to_json(&mission.params, &report),
    }
}

fn assert_same(test: &str, overrides: &[&str]) {
    let want = inproc(overrides);
    let got = over_ipc(test, overrides);
    assert!(!want.digests.is_empty());
    if let Some(t) = want
        .digests
        .lines()
        .zip(got.digests.lines())
        .position(|(a, b)| a != b)
    {
        panic!("{test}: digests differ first at tick {t}");
    }
    assert_eq!(want.digests.lines().count(), got.digests.lines().count());
    assert!(want.report == got.report, "{test}: reports differ");
}

#[test]
fn hunters_and_gatherers_over_iceoryx2_match_inproc() {
    assert_same("hg", &["mission.iterations=120", "mission.seed=3"]);
}

#[test]
fn one_barrier_per_phase_matches_too() {
    assert_same(
        "unfused",
        &[
            "mission.iterations=80",
            "mission.seed=5",
            "runtime.fuse_phases=false",
        ],
    );
}

#[test]
fn single_type_matches_inproc() {
    assert_same(
        "single",
        &[
            "scheme=\"single-type\"",
            "mission.iterations=80",
            "mission.seed=1",
        ],
    );
}

/// The test can fail: another seed gives other digests.
#[test]
fn another_seed_differs() {
    let a = inproc(&["mission.iterations=40", "mission.seed=1"]);
    let b = inproc(&["mission.iterations=40", "mission.seed=2"]);
    assert_ne!(a, b);
}

/// Every allocator other than the paper's over iceoryx2: the same bytes as in-process, fused
/// phases and not, on a perfect network and an imperfect one (CBBA's messages between the
/// gatherers' processes; SSI's costs; the central planner's assignments in the observations).
#[test]
fn every_allocator_matches_inproc() {
    for a in ["greedy", "ssi", "cbba", "central"] {
        let alloc = format!("allocator=\"{a}\"");
        assert_same(
            &format!("alloc-{a}"),
            &[&alloc, "mission.iterations=250", "mission.seed=2"],
        );
        assert_same(
            &format!("alloc-{a}-lossy"),
            &[
                &alloc,
                "mission.iterations=150",
                "mission.seed=4",
                "comms.latency_to_hunter=1",
                "comms.latency_to_gatherer=1",
                "comms.loss=0.2",
                "runtime.fuse_phases=false",
            ],
        );
    }
}
