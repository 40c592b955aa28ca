//! Deaths seen the moment they happen. A thread of the world process holds a pidfd (Linux
//! 5.3+) for each joined agent process and waits on them; when one becomes readable (the
//! process exited) it says which slot and wakes the world through the world's own event
//! (`ev/world`, from a node of its own, `world-exits`), so that a barrier waiting for that
//! process looks at once instead of at its next periodic look (`DEAD_CHECK`). The death itself
//! is still established, and iceoryx2's stale resources removed, by the world's usual checks;
//! where a pidfd cannot be had (an older kernel, a process of another host), those periodic
//! looks still find it.

use hgmp_shm::MissionEnv;
use rustix::event::{PollFd, PollFlags, poll};
use rustix::fd::OwnedFd;
use rustix::process::{Pid, PidfdFlags, pidfd_open};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tracing::debug;

/// The world's side of the exit watcher.
pub(super) struct Exits {
    pids: Vec<u32>,
    to_thread: Option<Sender<Vec<u32>>>,
    wake: Option<OwnedFd>,
    exited: Receiver<usize>,
    thread: Option<JoinHandle<()>>,
}

impl Exits {
    /// Start the watcher for the mission `env` (none if this kernel has no pidfds).
    pub(super) fn start(env: &MissionEnv) -> Option<Exits> {
        pidfd_open(
            Pid::from_raw(std::process::id() as i32)?,
            PidfdFlags::empty(),
        )
        .ok()?;
        let (wake_read, wake_write) = rustix::pipe::pipe().ok()?;
        let (to_thread, from_world) = mpsc::channel::<Vec<u32>>();
        let (tx, exited) = mpsc::channel();
        let env = env.clone();
        let thread = std::thread::Builder::new()
            .name("exits".into())
            .spawn(move || watch(&env, &wake_read, &from_world, &tx))
            .ok()?;
        Some(Exits {
            pids: Vec::new(),
            to_thread: Some(to_thread),
            wake: Some(wake_write),
            exited,
            thread: Some(thread),
        })
    }

    /// Watch these processes (`pids[slot]`, 0: none); a change is sent to the thread.
    pub(super) fn sync(&mut self, pids: Vec<u32>) {
        if pids == self.pids {
            return;
        }
        self.pids = pids.clone();
        if let (Some(tx), Some(wake)) = (&self.to_thread, &self.wake)
            && tx.send(pids).is_ok()
        {
            let _ = rustix::io::write(wake, &[1]);
        }
    }

    /// Whether a watched process exited since the last call.
    pub(super) fn take_exited(&self) -> bool {
        let mut any = false;
        while self.exited.try_recv().is_ok() {
            any = true;
        }
        any
    }
}

impl Drop for Exits {
    fn drop(&mut self) {
        // The channel closing and a byte on the pipe end the thread.
        self.to_thread = None;
        if let Some(wake) = self.wake.take() {
            let _ = rustix::io::write(&wake, &[0]);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A pidfd for `pid`, or none (gone already, another namespace).
fn open(pid: u32) -> Option<OwnedFd> {
    let pid = Pid::from_raw(i32::try_from(pid).ok()?)?;
    pidfd_open(pid, PidfdFlags::empty()).ok()
}

/// The thread: wait on the pidfds and the wake pipe; report each exit once.
fn watch(env: &MissionEnv, wake: &OwnedFd, pids: &Receiver<Vec<u32>>, exited: &Sender<usize>) {
    // The world's bell (the world made the bells file before it started this thread).
    let deadline = Instant::now() + Duration::from_secs(5);
    let bells = match hgmp_shm::Bells::open(env, deadline) {
        Ok(b) => {
            debug!("exit watcher up");
            b
        }
        Err(e) => {
            debug!("no exit watcher: {e}");
            return;
        }
    };
    // (slot, pid, its pidfd, reported already)
    let mut watched: Vec<(usize, u32, Option<OwnedFd>, bool)> = Vec::new();
    loop {
        let mut fds = vec![PollFd::new(wake, PollFlags::IN)];
        let open: Vec<usize> = (0..watched.len())
            .filter(|&i| !watched[i].3 && watched[i].2.is_some())
            .collect();
        for &i in &open {
            if let Some(fd) = &watched[i].2 {
                fds.push(PollFd::new(fd, PollFlags::IN));
            }
        }
        if poll(&mut fds, None).is_err() {
            // EINTR (a signal): wait again.
            continue;
        }
        let woken = !fds[0].revents().is_empty();
        let fired: Vec<usize> = open
            .iter()
            .zip(&fds[1..])
            .filter(|(_, p)| !p.revents().is_empty())
            .map(|(&i, _)| i)
            .collect();
        drop(fds);
        for i in fired {
            debug!(slot = watched[i].0, pid = watched[i].1, "exited (pidfd)");
            watched[i].3 = true;
            if exited.send(watched[i].0).is_err() {
                return;
            }
            bells.ring(hgmp_shm::Door::World);
        }
        if woken {
            let mut buf = [0u8; 64];
            let _ = rustix::io::read(wake, &mut buf);
            let mut newest = None;
            loop {
                match pids.try_recv() {
                    Ok(p) => newest = Some(p),
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => return,
                }
            }
            if let Some(p) = newest {
                watched = rewatch(watched, &p);
                debug!(watched = watched.len(), "exit watcher: new pids");
            }
        }
    }
}

/// The watch list for `pids`: a slot whose pid is unchanged keeps its pidfd (and whether its
/// exit was reported); a new pid gets a new pidfd.
fn rewatch(
    mut old: Vec<(usize, u32, Option<OwnedFd>, bool)>,
    pids: &[u32],
) -> Vec<(usize, u32, Option<OwnedFd>, bool)> {
    let mut out = Vec::new();
    for (slot, &pid) in pids.iter().enumerate().filter(|(_, p)| **p != 0) {
        match old.iter().position(|w| w.0 == slot && w.1 == pid) {
            Some(i) => out.push(old.swap_remove(i)),
            None => out.push((slot, pid, open(pid), false)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_pid_gets_a_new_pidfd_and_an_unchanged_one_keeps_its_state() {
        let me = std::process::id();
        let w = rewatch(Vec::new(), &[0, me, u32::MAX - 1]);
        assert_eq!(w.len(), 2);
        assert!(w[0].2.is_some() && w[0].0 == 1);
        // A pid that does not exist is watched without a descriptor.
        assert!(w[1].2.is_none());
        let mut w = w;
        w[0].3 = true;
        let w = rewatch(w, &[0, me, 0]);
        assert_eq!(w.len(), 1);
        assert!(w[0].3, "the reported exit is remembered");
        let w = rewatch(w, &[0, 0, me]);
        assert_eq!((w[0].0, w[0].3), (2, false));
    }
}
