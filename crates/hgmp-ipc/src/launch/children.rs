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

/// Removes a launched mission's files when dropped (after its processes are gone).
pub(super) struct Cleanup<'a>(pub(super) &'a MissionEnv);

impl Drop for Cleanup<'_> {
    fn drop(&mut self) {
        self.0.cleanup_after_world();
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
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|e| IpcError::io(format!("starting {id}"), e))
    }
}
