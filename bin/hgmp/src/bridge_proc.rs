//! The bridge between hosts as a child process: `hgmp-bridge`, a binary of its own so that
//! `hgmp` never builds or links Zenoh (docs/architecture.md, "The bridge, a process of its
//! own"). It is found beside this binary; when it is missing, the error says the command that
//! builds or installs it. Started like an agent of `hgmp run`: it dies with this process
//! (`--parent`), says on its standard output that it is up or why it failed
//! (`hgmp_shm::BridgeSays`), and finishes when its standard input closes.

use crate::Failure;
use hgmp_shm::BridgeSays;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

/// The command that installs the bridge beside an installed `hgmp`.
pub const INSTALL: &str = "cargo install --path bin/hgmp-bridge --locked";

/// How long a bridge asked to finish (or whose parent's work failed) gets before it is killed.
const GRACE: Duration = Duration::from_secs(2);

/// The command that puts `hgmp-bridge` in `dir`, the folder of this `hgmp`: a cargo build of
/// the same profile for a target folder (it holds `CACHEDIR.TAG`), else the install.
fn build_command(dir: &Path) -> String {
    let profile = dir.file_name().and_then(|n| n.to_str());
    let target = dir
        .parent()
        .is_some_and(|t| t.join("CACHEDIR.TAG").is_file());
    match profile {
        Some("release") if target => "cargo build --release -p hgmp-bridge".into(),
        Some("debug") if target => "cargo build -p hgmp-bridge".into(),
        _ => match dir.parent().filter(|_| profile == Some("bin")) {
            Some(root) => format!("{INSTALL} --root {}", root.display()),
            None => INSTALL.into(),
        },
    }
}

/// `hgmp-bridge` beside this binary, or bad input naming the command that puts it there.
pub fn exe() -> Result<PathBuf, Failure> {
    let me = std::env::current_exe()
        .map_err(|e| Failure::Run(anyhow::anyhow!("finding the hgmp executable: {e}")))?;
    let path = me.with_file_name("hgmp-bridge");
    if path.is_file() {
        return Ok(path);
    }
    let dir = me.parent().unwrap_or(Path::new("."));
    Err(Failure::Input(format!(
        "a mission across hosts needs hgmp-bridge (the Zenoh bridge, a binary of its own), and \
         there is none beside this hgmp in {}: `{}` puts it there",
        dir.display(),
        build_command(dir)
    )))
}

/// What a bridge process said, or why its output was not records.
type Said = Result<BridgeSays, String>;

/// A running `hgmp-bridge`, killed and reaped when dropped (after [`GRACE`] to finish).
pub struct BridgeProc {
    child: Child,
    stdin: Option<ChildStdin>,
    said: Receiver<Said>,
    /// It exited with success (its output is over).
    ended: bool,
}

fn status_text(s: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (s.code(), s.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(sig)) => format!("was killed by signal {sig}"),
        _ => format!("ended: {s}"),
    }
}

impl BridgeProc {
    /// Start `hgmp-bridge SIDE ARGS` and wait, up to `up_within`, until it says it is up.
    pub fn start(side: &str, args: &[String], up_within: Duration) -> Result<BridgeProc, Failure> {
        let exe = exe()?;
        let mut child = Command::new(&exe)
            .arg(side)
            .args(args)
            .arg("--parent")
            .arg(std::process::id().to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| Failure::Run(anyhow::anyhow!("starting {}: {e}", exe.display())))?;
        let stdin = child.stdin.take();
        let out = child.stdout.take();
        let (tx, said) = std::sync::mpsc::channel();
        if let Some(mut out) = out {
            std::thread::spawn(move || {
                // Bounded by the child: its output ends when it exits.
                loop {
                    let r = BridgeSays::read_from(&mut out);
                    let last = !matches!(r, Ok(Some(_)));
                    let sent = match r {
                        Ok(Some(s)) => tx.send(Ok(s)),
                        Ok(None) => break,
                        Err(e) => tx.send(Err(e.to_string())),
                    };
                    if last || sent.is_err() {
                        break;
                    }
                }
            });
        }
        let mut p = BridgeProc {
            child,
            stdin,
            said,
            ended: false,
        };
        match p.said.recv_timeout(up_within) {
            Ok(Ok(BridgeSays::Up)) => Ok(p),
            Ok(Ok(BridgeSays::Failed { input, why })) => Err(p.ended_with(input, why)),
            Ok(Ok(other)) => Err(Failure::Run(anyhow::anyhow!(
                "the zenoh bridge said {other:?} before it was up"
            ))),
            Ok(Err(e)) => Err(Failure::Run(anyhow::anyhow!("the zenoh bridge: {e}"))),
            Err(RecvTimeoutError::Timeout) => Err(Failure::Run(anyhow::anyhow!(
                "the zenoh bridge did not come up within {} s",
                up_within.as_secs()
            ))),
            Err(RecvTimeoutError::Disconnected) => Err(p.wait_failure()),
        }
    }

    /// The bridge said it failed: wait for its exit, and the failure.
    fn ended_with(&mut self, input: bool, why: String) -> Failure {
        let _ = self.child.wait();
        if input {
            Failure::Input(why)
        } else {
            Failure::Run(anyhow::anyhow!("the zenoh bridge: {why}"))
        }
    }

    /// The next record, if one came (the watcher's frames); `Err` once the bridge failed or
    /// its output was not records. After a successful exit, `None` and [`Self::ended`].
    pub fn next(&mut self) -> Result<Option<BridgeSays>, Failure> {
        if self.ended {
            return Ok(None);
        }
        match self.said.try_recv() {
            Ok(Ok(BridgeSays::Failed { input, why })) => Err(self.ended_with(input, why)),
            Ok(Ok(s)) => Ok(Some(s)),
            Ok(Err(e)) => Err(Failure::Run(anyhow::anyhow!("the zenoh bridge: {e}"))),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => match self.child.wait() {
                Ok(s) if s.success() => {
                    self.ended = true;
                    Ok(None)
                }
                _ => Err(self.wait_failure()),
            },
        }
    }

    /// Whether the bridge exited with success.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// The next record within `timeout` (the watcher's mission file).
    pub fn next_within(&mut self, timeout: Duration) -> Result<Option<BridgeSays>, Failure> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(s) = self.next()? {
                return Ok(Some(s));
            }
            if Instant::now() >= end {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Wait for the bridge to exit; what went wrong, named (a failure it said, or its exit).
    fn wait_failure(&mut self) -> Failure {
        let status = self.child.wait();
        if let Some(f) = self.said_failure() {
            return f;
        }
        match status {
            Ok(s) => Failure::Run(anyhow::anyhow!(
                "the zenoh bridge (hgmp-bridge, pid {}) {}",
                self.child.id(),
                status_text(s)
            )),
            Err(e) => Failure::Run(anyhow::anyhow!("waiting for the zenoh bridge: {e}")),
        }
    }

    /// A failure the bridge said before its output ended.
    fn said_failure(&mut self) -> Option<Failure> {
        // Bounded: the reader thread ended with the output.
        while let Ok(s) = self.said.recv() {
            match s {
                Ok(BridgeSays::Failed { input: true, why }) => return Some(Failure::Input(why)),
                Ok(BridgeSays::Failed { why, .. }) => {
                    return Some(Failure::Run(anyhow::anyhow!("the zenoh bridge: {why}")));
                }
                Err(e) => return Some(Failure::Run(anyhow::anyhow!("the zenoh bridge: {e}"))),
                Ok(_) => {}
            }
        }
        None
    }

    /// Wait for the bridge to end on its own (the world's side: it hands the mission's end to
    /// the other hosts first).
    pub fn join(mut self) -> Result<(), Failure> {
        match self.child.wait() {
            Ok(s) if s.success() => Ok(()),
            _ => Err(self.wait_failure()),
        }
    }

    /// Ask the bridge to finish (this host's agents are done) and wait for its cleanup.
    pub fn finish(mut self) -> Result<(), Failure> {
        self.stdin = None;
        self.join()
    }

    /// The bridge's failure, if it ended with one within a moment (it could not reach the
    /// world, ...).
    pub fn failed(mut self) -> Option<Failure> {
        let end = Instant::now() + GRACE;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) if s.success() => return None,
                Ok(Some(_)) => return Some(self.wait_failure()),
                Ok(None) if Instant::now() < end => std::thread::sleep(Duration::from_millis(20)),
                _ => return None,
            }
        }
    }
}

impl Drop for BridgeProc {
    fn drop(&mut self) {
        self.stdin = None;
        let end = Instant::now() + GRACE;
        while matches!(self.child.try_wait(), Ok(None)) {
            if Instant::now() >= end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_missing_bridge_names_the_command_that_builds_it_there() {
        let dir = tempfile::tempdir().unwrap();
        let release = dir.path().join("release");
        std::fs::create_dir(&release).unwrap();
        assert_eq!(build_command(&release), INSTALL);
        std::fs::write(dir.path().join("CACHEDIR.TAG"), "").unwrap();
        assert_eq!(
            build_command(&release),
            "cargo build --release -p hgmp-bridge"
        );
        assert_eq!(
            build_command(&dir.path().join("debug")),
            "cargo build -p hgmp-bridge"
        );
        assert_eq!(
            build_command(Path::new("/opt/hgmp/bin")),
            format!("{INSTALL} --root /opt/hgmp")
        );
    }
}
