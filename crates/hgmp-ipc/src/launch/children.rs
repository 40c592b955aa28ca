//! The launcher's child processes: the worlds it forwards interrupts to, the children killed
//! and reaped whatever happens, the mission's files removed after them, and how the world's and
//! an agent's processes are started.

use super::LaunchArgs;
use crate::error::IpcError;
use hgmp_model::fault_plan::SelfPlayed;
use hgmp_model::messages::AgentId;
use hgmp_shm::MissionEnv;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

/// The world processes this launcher runs (several with `hgmp experiment --transport ipc`).
pub(super) static WORLDS: Mutex<Vec<u32>> = Mutex::new(Vec::new());

/// Ctrl-C (SIGINT) and SIGTERM do not end the launcher: they are passed on to its worlds, which
/// stop at once, write what they measured (marked incomplete) and tell their agents to leave;
/// the launcher then collects the report and cleans up as after any mission. (Ctrl-C in a
/// terminal reaches every process of the group anyway.)
pub(super) fn forward_interrupts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let set = ctrlc::set_handler(|| {
            let worlds = WORLDS.lock().map(|w| w.clone()).unwrap_or_default();
            for pid in worlds {
                let _ = nix::sys::signal::kill(
                    nix::unistd::Pid::from_raw(pid as i32),
                    nix::sys::signal::Signal::SIGINT,
                );
            }
        });
        if let Err(e) = set {
            tracing::warn!("cannot handle Ctrl-C: {e}");
        }
    });
}

/// Removes a launched mission's files, once its processes are gone: by [`Cleanup::now`], or
/// when dropped (a panic). Only what is the launcher's: never while a world of another launch
/// holds the name (`MissionEnv::clean_after_world`).
pub(super) struct Cleanup<'a> {
    env: &'a MissionEnv,
    done: bool,
}

impl<'a> Cleanup<'a> {
    pub(super) fn new(env: &'a MissionEnv) -> Self {
        Cleanup { env, done: false }
    }

    /// Clean up now (`ours`: this launch's world had the name); what is left after.
    pub(super) fn now(&mut self, ours: bool) -> Vec<PathBuf> {
        self.done = true;
        self.env.clean_after_world(ours)
    }
}

impl Drop for Cleanup<'_> {
    fn drop(&mut self) {
        if !self.done {
            self.env.clean_after_world(false);
        }
    }
}

/// The environment variable that tells an agent process the pid of the launcher that started
/// it.
const LAUNCHER_PID: &str = "HGMP_LAUNCHER_PID";

/// For a process a launcher started: the kernel sends it SIGTERM when its launcher dies (a
/// launcher killed with SIGKILL cannot take its agents with it otherwise, and an agent waiting
/// to join would wait out its join timeout). False if the launcher is gone already (it died
/// before this call), so the process should end now.
pub fn tie_to_launcher() -> bool {
    use rustix::process::{Signal, getppid, set_parent_process_death_signal};
    if let Err(e) = set_parent_process_death_signal(Some(Signal::TERM)) {
        tracing::warn!("no death signal from the launcher: {e}");
    }
    let launcher = std::env::var(LAUNCHER_PID)
        .ok()
        .and_then(|p| p.parse::<i32>().ok());
    match launcher {
        Some(pid) => getppid().is_some_and(|p| p.as_raw_nonzero().get() == pid),
        None => true,
    }
}

/// Child processes that are killed and reaped when dropped, whatever happened.
pub(super) struct Children(pub(super) Vec<(String, Child)>);

impl Children {
    /// Wait up to `grace` for every child to exit by itself, then kill the rest.
    pub(super) fn finish(&mut self, grace: Duration) {
        let end = Instant::now() + grace;
        for (name, c) in &mut self.0 {
            loop {
                match c.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() {
                            tracing::warn!("{name} exited with {status}");
                        }
                        break;
                    }
                    Ok(None) if Instant::now() < end => {
                        std::thread::sleep(Duration::from_millis(5))
                    }
                    _ => {
                        tracing::warn!("{name} did not exit in time: killed");
                        let _ = c.kill();
                        let _ = c.wait();
                        break;
                    }
                }
            }
        }
        self.0.clear();
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        for (_, c) in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

pub(super) fn log_args(dir: &Option<PathBuf>) -> Vec<String> {
    match dir {
        Some(d) => vec!["--log-dir".into(), d.display().to_string()],
        None => Vec::new(),
    }
}

/// The world's process of mission `name` (`supervised`: it waits for `go` before every tick).
pub(super) fn world_command(args: &LaunchArgs, name: &str, supervised: bool) -> Command {
    let mut cmd = Command::new(&args.exe);
    cmd.arg("world")
        .arg(format!("--mission={name}"))
        .arg("--launched")
        .arg("--progress");
    for t in &args.snapshots {
        cmd.arg("--snapshot-at").arg(t.to_string());
    }
    if supervised {
        cmd.arg("--supervised");
    }
    if let Some(c) = &args.config {
        cmd.arg("--config").arg(c);
    }
    for o in &args.overrides {
        cmd.arg("--set").arg(o);
    }
    cmd.args(&args.world_args)
        .args(log_args(&args.log_dir))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped());
    cmd
}

/// What starts an agent's process: the launch and the mission's name.
pub(super) struct Spawner<'a> {
    pub(super) args: &'a LaunchArgs,
    pub(super) mission: &'a str,
}

impl Spawner<'_> {
    /// Start agent `id`; it plays `plays` itself (the fault plan's crashes, and its absences as
    /// silences: a stopped process passes over what it missed).
    pub(super) fn agent(&self, id: AgentId, plays: &SelfPlayed) -> Result<Child, IpcError> {
        let mut cmd = Command::new(&self.args.exe);
        cmd.arg(id.role.name())
            .arg(format!("--mission={}", self.mission))
            .arg("--id")
            .arg(id.index.to_string())
            .arg("--launched");
        for t in &plays.crashes {
            cmd.arg("--crash-at").arg(t.to_string());
        }
        for (from, until) in &plays.absences {
            let ticks = until.map_or(u32::MAX - from, |u| u - from);
            cmd.arg("--silence").arg(format!("{from}:{ticks}"));
        }
        cmd.args(log_args(&self.args.log_dir))
            .env(LAUNCHER_PID, std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|e| IpcError::io(format!("starting {id}"), e))
    }
}
