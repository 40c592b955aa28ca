//! Whether a process of the mission is still alive, as the kernel says: its `/proc/PID/stat`
//! exists, it is not a zombie, and it started when the process we knew started (so a reused
//! pid is never taken for the same process). The world checks its agents this way beside
//! iceoryx2's dead-node detection (which misses a process killed while its node was being
//! set up), and agents check their world, so that nobody gives up on a process that is alive
//! and nobody waits for one that is dead.

/// A process by pid and start time (clock ticks after boot, field 22 of `/proc/PID/stat`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProcId {
    pub pid: u32,
    pub start: u64,
}

/// The state letter and start time of `pid`, if it exists.
fn stat(pid: u32) -> Option<(u8, u64)> {
    if pid == 0 {
        return None;
    }
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is parenthesised and may hold spaces: read after its end.
    let (_, rest) = text.rsplit_once(") ")?;
    let mut fields = rest.split(' ');
    let state = *fields.next()?.as_bytes().first()?;
    // Fields 3.. follow; the start time is field 22, the 20th after the name.
    let start = fields.nth(18)?.parse().ok()?;
    Some((state, start))
}

impl ProcId {
    /// The live process `pid` now (none: no such process, or a zombie).
    pub fn of(pid: u32) -> Option<ProcId> {
        match stat(pid)? {
            (b'Z' | b'X' | b'x', _) => None,
            (_, start) => Some(ProcId { pid, start }),
        }
    }

    /// This process.
    pub fn me() -> ProcId {
        ProcId::of(std::process::id()).unwrap_or(ProcId {
            pid: std::process::id(),
            start: 0,
        })
    }

    /// Whether the process is still running (or stopped: a stopped process is alive).
    pub fn alive(&self) -> bool {
        ProcId::of(self.pid).is_some_and(|p| self.start == 0 || p.start == self.start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    #[test]
    fn a_child_is_alive_until_it_exits_and_a_zombie_is_dead() {
        assert!(ProcId::me().alive());
        let mut child = Command::new("sleep").arg("30").spawn().unwrap();
        let id = ProcId::of(child.id()).unwrap();
        assert!(id.alive());
        child.kill().unwrap();
        // Not reaped yet: a zombie, which is dead.
        let end = std::time::Instant::now() + std::time::Duration::from_secs(5);
        while id.alive() && std::time::Instant::now() < end {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert!(!id.alive());
        child.wait().unwrap();
        assert!(!id.alive());
        assert_eq!(ProcId::of(0), None);
    }

    #[test]
    fn another_start_time_is_another_process() {
        let me = ProcId::me();
        let other = ProcId {
            start: me.start + 1,
            ..me
        };
        assert!(!other.alive());
    }
}
