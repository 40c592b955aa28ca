//! Helpers of the multi-process tests: missions isolated by name and runtime directory, a
//! watchdog on every process, and the check that nothing of a mission is left behind; network
//! namespaces (`netns`), and how the soak judges a run (`verdict`).

#![allow(dead_code)]

pub mod netns;
pub mod verdict;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Whether every test must run (`HGMP_REQUIRE_ALL=1`, as `.ci/run` sets): a missing
/// prerequisite then fails the test instead of skipping it.
pub fn require_all() -> bool {
    std::env::var("HGMP_REQUIRE_ALL").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// `test` cannot run here (`why`; `fix` says what to install): a failure under
/// [`require_all`], else one `SKIPPED` line (which `scripts/test` counts) and the caller returns.
pub fn unmet(test: &str, why: &str, fix: &str) {
    assert!(
        !require_all(),
        "{test} cannot run: {why}; {fix} (HGMP_REQUIRE_ALL is set: every test must run)"
    );
    eprintln!("SKIPPED {test}: {why}; {fix}");
}

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A test's own mission: a unique name and its own runtime directory.
pub struct Mission {
    pub name: String,
    pub dir: tempfile::TempDir,
}

impl Mission {
    pub fn new(test: &str) -> Self {
        Mission {
            // Short: iceoryx2's socket paths (runtime dir + name + file) must fit 107 bytes.
            name: format!(
                "t{:06x}-{}",
                hgmp_model::wire::fnv1a(test.as_bytes()) & 0xff_ffff,
                std::process::id()
            ),
            dir: tempfile::tempdir().expect("a temp dir"),
        }
    }

    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.path().join(file)
    }

    /// `hgmp` with this mission's runtime directory.
    pub fn hgmp(&self) -> Command {
        self.hgmp_at(Path::new(env!("CARGO_BIN_EXE_hgmp")))
    }

    /// As [`Mission::hgmp`], with the executable at `exe` (another build of it).
    pub fn hgmp_at(&self, exe: &Path) -> Command {
        let mut c = Command::new(exe);
        c.current_dir(repo())
            .env("HGMP_RUNTIME_DIR", self.dir.path().join("rt"))
            .stdin(Stdio::null());
        c
    }

    /// What of this mission is still on the machine: shared memory with its prefix, files in
    /// its runtime directory, processes naming it.
    pub fn leftovers(&self) -> Vec<String> {
        let prefix = hgmp_ipc::MissionEnv::new(&self.name)
            .expect("a valid name")
            .prefix;
        let mut out: Vec<String> = std::fs::read_dir("/dev/shm")
            .map(|rd| {
                rd.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.starts_with(&prefix))
                    .collect()
            })
            .unwrap_or_default();
        let rt = self.dir.path().join("rt");
        if let Ok(rd) = std::fs::read_dir(&rt) {
            out.extend(
                rd.filter_map(|e| e.ok())
                    .map(|e| e.path().display().to_string()),
            );
        }
        out.extend(processes_naming(&self.name));
        out
    }

    pub fn assert_clean(&self) {
        let left = self.leftovers();
        assert!(left.is_empty(), "mission {} left: {left:?}", self.name);
    }
}

/// Command lines of live processes that contain `word`.
pub fn processes_naming(word: &str) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(cmd) = std::fs::read(e.path().join("cmdline")) else {
            continue;
        };
        let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
        // A zombie has an empty command line; the test process itself does not name missions.
        if cmd.contains(word) {
            out.push(format!("pid {}: {cmd}", e.file_name().to_string_lossy()));
        }
    }
    out
}

/// Run to the end or kill after `timeout` and fail: a multi-process test never hangs.
pub fn watchdog(mut cmd: Command, timeout: Duration) -> Output {
    let child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hgmp starts");
    wait_with_watchdog(child, timeout)
}

pub fn wait_with_watchdog(mut child: Child, timeout: Duration) -> Output {
    let end = Instant::now() + timeout;
    loop {
        match child.try_wait().expect("try_wait") {
            Some(_) => return child.wait_with_output().expect("output"),
            None if Instant::now() > end => {
                let _ = child.kill();
                let out = child.wait_with_output().expect("output");
                panic!(
                    "watchdog: killed after {timeout:?}\nstdout: {}\nstderr: {}",
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            None => std::thread::sleep(Duration::from_millis(10)),
        }
    }
}

/// Run a mission with `args` in-process and multi-process; return (inproc, ipc) JSON and
/// digests.
pub fn both(m: &Mission, args: &[&str], timeout: Duration) -> ((String, String), (String, String)) {
    let mut out = Vec::new();
    for transport in ["inproc", "ipc"] {
        let (json, dig) = (
            m.path(&format!("{transport}.json")),
            m.path(&format!("{transport}.digests")),
        );
        let mut c = m.hgmp();
        c.args(["run", "-q", "--transport", transport, "--mission", &m.name])
            .args(args)
            .arg("--json")
            .arg(&json)
            .arg("--digests")
            .arg(&dig);
        let o = watchdog(c, timeout);
        assert!(
            o.status.success(),
            "{transport} {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        out.push((
            std::fs::read_to_string(json).unwrap(),
            std::fs::read_to_string(dig).unwrap(),
        ));
    }
    let ipc = out.pop().unwrap();
    (out.pop().unwrap(), ipc)
}

/// Run the mission of `config` for each seed (with `extra` arguments) in both transports and
/// require the same digests, tick by tick, and the same report, byte for byte; nothing left
/// behind after each.
pub fn assert_equivalent(test: &str, config: &str, seeds: &[u64], extra: &[&str]) {
    let m = Mission::new(test);
    for seed in seeds {
        let seed = seed.to_string();
        let mut args = vec!["--config", config, "--seed", &seed];
        args.extend_from_slice(extra);
        let ((jin, din), (jipc, dipc)) = both(&m, &args, Duration::from_secs(60));
        assert_eq!(
            din.lines().count(),
            dipc.lines().count(),
            "{config} {extra:?} seed {seed}: tick counts"
        );
        for (t, (a, b)) in din.lines().zip(dipc.lines()).enumerate() {
            assert_eq!(
                a, b,
                "{config} {extra:?} seed {seed}: digests differ first at line {t}"
            );
        }
        assert!(
            jin == jipc,
            "{config} {extra:?} seed {seed}: reports differ"
        );
        m.assert_clean();
    }
}

/// Start this mission's world by hand (`hgmp world --mission ..` and `args`); its standard
/// output is piped only with `--progress`, so that an unread pipe never fills.
pub fn spawn_world(m: &Mission, args: &[&str]) -> Child {
    let mut c = m.hgmp();
    c.args(["world", "--mission", &m.name]).args(args);
    let out = if args.contains(&"--progress") {
        Stdio::piped()
    } else {
        Stdio::null()
    };
    c.stdout(out)
        .stderr(Stdio::piped())
        .spawn()
        .expect("the world starts")
}

/// Start agent processes of this mission by hand (`hgmp hunter --mission .. --id ..`).
pub fn spawn_agents(m: &Mission, agents: &[(&str, u32)]) -> Vec<Child> {
    agents
        .iter()
        .map(|(role, id)| {
            let mut c = m.hgmp();
            c.args([role, "--mission", &m.name, "--id", &id.to_string()]);
            c.stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("an agent starts")
        })
        .collect()
}

/// The six agents of the paper's mission.
pub const PAPER_TEAM: [(&str, u32); 6] = [
    ("hunter", 0),
    ("hunter", 1),
    ("hunter", 2),
    ("hunter", 3),
    ("gatherer", 0),
    ("gatherer", 1),
];
