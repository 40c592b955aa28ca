//! The agent processes of a launch: the IO half of the launcher's book. They are started,
//! signalled, killed and looked at here, as the book's actions say; the book decides, this
//! only does and says what it saw. Processes still here when this is dropped are killed.

use super::book::{Exit, Outcome, Signal};
use super::children::Spawner;
use crate::error::IpcError;
use hgmp_model::fault_plan::SelfPlayed;
use hgmp_model::messages::AgentId;
use nix::sys::signal::{Signal as Sig, kill};
use nix::unistd::Pid;
use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// One agent's current process.
struct Proc {
    id: AgentId,
    child: Child,
    /// Its exit was seen by a look (and told to the book).
    exit_seen: bool,
}

/// Every agent process the launcher started, in the order of their first start.
pub(super) struct Agents<'a> {
    spawner: &'a Spawner<'a>,
    procs: Vec<Proc>,
}

impl<'a> Agents<'a> {
    pub(super) fn new(spawner: &'a Spawner<'a>) -> Self {
        Agents {
            spawner,
            procs: Vec::new(),
        }
    }

    fn find(&mut self, id: AgentId) -> Option<&mut Proc> {
        self.procs.iter_mut().find(|p| p.id == id)
    }

    /// Start `id`'s process (its earlier one is dead), playing `plays` itself.
    pub(super) fn spawn(&mut self, id: AgentId, plays: &SelfPlayed) -> Result<(), IpcError> {
        let child = self.spawner.agent(id, plays)?;
        match self.find(id) {
            Some(p) => {
                p.child = child;
                p.exit_seen = false;
            }
            None => self.procs.push(Proc {
                id,
                child,
                exit_seen: false,
            }),
        }
        Ok(())
    }

    /// How `id`'s current process ended, if it has (none: still there, or never started).
    pub(super) fn exit_status(&mut self, id: AgentId) -> Option<ExitStatus> {
        self.find(id)?.child.try_wait().ok().flatten()
    }

    /// The processes that exited since the last look, in the order of `procs`.
    pub(super) fn look(&mut self) -> Vec<Exit> {
        let mut out = Vec::new();
        for p in self.procs.iter_mut().filter(|p| !p.exit_seen) {
            if let Some(status) = p.child.try_wait().ok().flatten() {
                p.exit_seen = true;
                out.push(Exit {
                    agent: p.id,
                    pid: p.child.id(),
                    status,
                });
            }
        }
        out
    }

    /// Play a fault: send `signal` to `id`'s process if it runs.
    pub(super) fn play(&mut self, id: AgentId, signal: Option<Signal>) -> Outcome {
        let Some(p) = self.find(id) else {
            return Outcome::NotRunning;
        };
        if !matches!(p.child.try_wait(), Ok(None)) {
            return Outcome::NotRunning;
        }
        let sig = match signal {
            None => return Outcome::Done,
            Some(Signal::Kill) => Sig::SIGKILL,
            Some(Signal::Stop) => Sig::SIGSTOP,
            Some(Signal::Continue) => Sig::SIGCONT,
        };
        if let Err(why) = send(&p.child, sig) {
            return Outcome::Failed(why);
        }
        match signal {
            // Reaped now, so that the world sees a dead node at once.
            Some(Signal::Kill) => {
                let _ = p.child.wait();
            }
            Some(Signal::Stop) => wait_stopped(&p.child),
            _ => {}
        }
        Outcome::Done
    }

    /// SIGKILL `id`'s process if it is still there, and reap it (a process reaped already is
    /// left alone: its pid may be another's now).
    pub(super) fn kill(&mut self, id: AgentId) {
        if let Some(p) = self.find(id)
            && matches!(p.child.try_wait(), Ok(None))
        {
            let _ = send(&p.child, Sig::SIGKILL);
            let _ = p.child.wait();
        }
    }

    /// SIGCONT the processes of `ids` (stopped ones cannot hear the end of the mission).
    pub(super) fn resume(&mut self, ids: &[AgentId]) {
        for &id in ids {
            if let Some(p) = self.find(id) {
                let _ = send(&p.child, Sig::SIGCONT);
            }
        }
    }

    /// The processes, named, for the launcher's last wait (`Children::finish`).
    pub(super) fn into_children(mut self) -> Vec<(String, Child)> {
        std::mem::take(&mut self.procs)
            .into_iter()
            .map(|p| (p.id.to_string(), p.child))
            .collect()
    }
}

impl Drop for Agents<'_> {
    fn drop(&mut self) {
        for p in &mut self.procs {
            let _ = p.child.kill();
            let _ = p.child.wait();
        }
    }
}

fn send(child: &Child, s: Sig) -> Result<(), String> {
    kill(Pid::from_raw(child.id() as i32), s).map_err(|e| e.to_string())
}

/// Wait (at most 1 s) until the kernel shows `child` stopped.
fn wait_stopped(child: &Child) {
    let path = format!("/proc/{}/stat", child.id());
    let end = Instant::now() + Duration::from_secs(1);
    while Instant::now() < end {
        let stopped = std::fs::read_to_string(&path).ok().is_some_and(|s| {
            // The state is the field after the parenthesised command name.
            s.rsplit_once(") ")
                .is_some_and(|(_, rest)| rest.starts_with('T') || rest.starts_with('t'))
        });
        if stopped {
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
