//! Doorbells: how the processes of a mission wake each other. One futex word per process (cell
//! 1 the world, cell `2 + slot` an agent) in a small shared-memory file beside iceoryx2's
//! (`<iceoryx2 root>/bells`, so in `/dev/shm` and removed with the mission). A ring bumps the
//! cell's sequence and makes a `FUTEX_WAKE` only when somebody sleeps on it; a wait is one
//! `FUTEX_WAIT` with a timeout. iceoryx2 0.10's events (a Unix datagram socket per listener)
//! cost 8 system calls a side for the same (BENCHMARKS.md, "Wake-ups through futexes").
//!
//! Cell 0 is everyone's: where the kernel has `futex_waitv` (Linux 5.16), an agent waits on its
//! own cell and on that one at once, and the world wakes every agent for a phase with one
//! ring there, one `FUTEX_WAKE` for all instead of one per agent (with 500 agents the world was
//! preempted by the agents it woke, again and again, before its fan-out was over).
//!
//! Processes that block on iceoryx2 `WaitSet`s instead (the Zenoh bridge's proxies of remote
//! agents, the remote host's stand-in for the world) mark their cell *evented*: a [`Bell`]
//! then also notifies the cell's iceoryx2 event. Every wait has a timeout and callers look at
//! their ports after it, so a process that scribbles on the file (it is the mission's, like
//! iceoryx2's own segments) can cost wake-ups, never a message.
//!
//! Each cell also holds the word through which the world's host's bridge, a process of its
//! own, tells the world what it knows of the agents on other hosts (`away.rs`).

use crate::env::MissionEnv;
use crate::error::ShmError;
use crate::mapping::Shared;
use crate::ports::S;
use iceoryx2::port::notifier::Notifier;
use rustix::thread::futex;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering::SeqCst};
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, Instant};

const MAGIC: u64 = u64::from_le_bytes(*b"hgmpbell");
const VERSION: u32 = 3;
/// A cell a cache line, so that rings of different processes do not share one.
const CELL: usize = 64;
const HEADER: usize = 64;

/// Who a bell wakes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Door {
    World,
    Slot(u32),
    /// Every agent that waits on its own door (see the module's doc).
    Everyone,
}

impl Door {
    fn cell(self) -> usize {
        match self {
            Door::Everyone => 0,
            Door::World => 1,
            Door::Slot(s) => 2 + s as usize,
        }
    }

    /// The iceoryx2 event service of the same process (everyone's door has none: nobody
    /// waits there on a `WaitSet`).
    pub(crate) fn event_name(self) -> Option<String> {
        match self {
            Door::World => Some("ev/world".into()),
            Door::Slot(s) => Some(format!("ev/{s}")),
            Door::Everyone => None,
        }
    }
}

#[repr(C)]
struct Cell {
    /// Bumped by every ring: the futex word.
    seq: AtomicU32,
    /// Processes in (or entering) a wait on `seq`.
    waiters: AtomicU32,
    /// Non-zero: the owner waits on the iceoryx2 event too (see the module's doc).
    evented: AtomicU32,
    /// 1 + the CPU the last ring came from (0: none yet), for [`Waiter::idle`].
    rung_from: AtomicU32,
    /// The bridge's word (`away.rs`): in an agent's cell non-zero while the agent is gone, in
    /// the world's cell the count of messages the bridge refused.
    bridge: AtomicU32,
}

/// Whether rings at `door` note the ringer's CPU: an agent's only (the world polls in its
/// barrier whoever replied last, and nobody waits at everyone's door alone).
fn notes_ringer(door: Door) -> bool {
    matches!(door, Door::Slot(_))
}

/// 1 + the CPU this thread runs on (the vDSO's `getcpu`: no system call).
fn this_cpu() -> u32 {
    rustix::thread::sched_getcpu() as u32 + 1
}

struct Map {
    mem: Shared,
    cells: usize,
    /// The world found `futex_waitv`: agents also wait at everyone's door.
    broadcast: bool,
    path: PathBuf,
    ino: u64,
}

/// The mission's bells file, mapped (one mapping per file and process, shared by clones).
#[derive(Clone)]
pub struct Bells(Arc<Map>);

impl std::fmt::Debug for Bells {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Bells({}, {} cells)",
            self.0.path.display(),
            self.0.cells
        )
    }
}

fn path_of(env: &MissionEnv) -> PathBuf {
    env.iox_root.join("bells")
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> ShmError {
    move |e| ShmError::io(what, e)
}

/// The mappings this process holds, so that every bell of a process shares one.
static MAPPED: Mutex<Vec<Weak<Map>>> = Mutex::new(Vec::new());

impl Bells {
    /// Make the bells file of a mission of `agents` agents (the world, before any agent may
    /// ring). Written under another name and renamed, so that a process still holding an
    /// older file of the same name never sees it shrink.
    pub fn create(env: &MissionEnv, agents: usize) -> Result<Bells, ShmError> {
        let path = path_of(env);
        let cells = agents + 2;
        let len = HEADER + cells * CELL;
        let (file, tmp) = crate::mapping::create_new(&env.iox_root, &path, len)?;
        let mut map = map(&file, &path, len, cells)?;
        map.broadcast = waitv_works();
        // SAFETY: the header lies in the mapping; nobody else has the file yet.
        unsafe {
            let h = map.mem.base();
            std::ptr::write_unaligned(h.add(8).cast::<u32>(), VERSION);
            std::ptr::write_unaligned(h.add(12).cast::<u32>(), cells as u32);
            std::ptr::write_unaligned(h.add(16).cast::<u32>(), u32::from(map.broadcast));
            (*h.cast::<std::sync::atomic::AtomicU64>()).store(MAGIC, SeqCst);
        }
        std::fs::rename(&tmp, &path).map_err(io(format!("renaming {}", tmp.display())))?;
        map.ino = inode(&path).unwrap_or(0);
        let arc = Arc::new(map);
        remember(&arc);
        Ok(Bells(arc))
    }

    /// Open the mission's bells file, waiting for the world to make it until `deadline`.
    pub fn open(env: &MissionEnv, deadline: Instant) -> Result<Bells, ShmError> {
        let path = path_of(env);
        loop {
            match Self::try_open(&path) {
                Ok(b) => return Ok(b),
                Err(e) if Instant::now() >= deadline => return Err(e),
                Err(_) => std::thread::sleep(Duration::from_millis(1)),
            }
        }
    }

    fn try_open(path: &Path) -> Result<Bells, ShmError> {
        let ino = inode(path).map_err(io(format!("opening {}", path.display())))?;
        if let Some(m) = cached(path, ino) {
            return Ok(Bells(m));
        }
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(io(format!("opening {}", path.display())))?;
        let len = file
            .metadata()
            .map_err(io(format!("reading {}", path.display())))?
            .len() as usize;
        let bad = |why: &str| ShmError::Bells {
            path: path.to_path_buf(),
            why: why.into(),
        };
        if len < HEADER + 2 * CELL {
            return Err(bad("shorter than two cells"));
        }
        let mut map = map(&file, path, len, 0)?;
        // SAFETY: the header lies in the mapping (len >= HEADER).
        let (magic, version, cells, broadcast) = unsafe {
            let h = map.mem.base();
            (
                (*h.cast::<std::sync::atomic::AtomicU64>()).load(SeqCst),
                std::ptr::read_unaligned(h.add(8).cast::<u32>()),
                std::ptr::read_unaligned(h.add(12).cast::<u32>()) as usize,
                std::ptr::read_unaligned(h.add(16).cast::<u32>()) == 1,
            )
        };
        if magic != MAGIC || version != VERSION {
            return Err(bad("no magic number or another version"));
        }
        if HEADER + cells * CELL > len {
            return Err(bad("its header counts more cells than it holds"));
        }
        map.cells = cells;
        map.broadcast = broadcast;
        map.ino = ino;
        let arc = Arc::new(map);
        remember(&arc);
        Ok(Bells(arc))
    }

    fn cell(&self, door: Door) -> Option<&Cell> {
        self.cell_at(door.cell())
    }

    /// The bridge's word of `door`'s cell (`away.rs`), if the door is in the file.
    pub(crate) fn bridge_word(&self, door: Door) -> Option<&AtomicU32> {
        self.cell(door).map(|c| &c.bridge)
    }

    /// How many agents' doors the file holds.
    pub(crate) fn agents(&self) -> usize {
        self.0.cells.saturating_sub(2)
    }

    fn cell_at(&self, i: usize) -> Option<&Cell> {
        // SAFETY: cell `i` lies in the mapping (checked), which lives as long as `self`.
        (i < self.0.cells)
            .then(|| unsafe { &*self.0.mem.base().add(HEADER + i * CELL).cast::<Cell>() })
    }

    /// The hostile fixture's attack on the file: every cell's sleeper count cleared (rings
    /// then wake nobody), its sequence moved by `salt`, its evented flag set. What honest
    /// processes lose is wake-ups until their waits time out.
    #[cfg(feature = "fixtures")]
    #[doc(hidden)]
    pub fn scribble(&self, salt: u32) {
        for i in 0..self.0.cells {
            if let Some(c) = self.cell_at(i) {
                c.waiters.store(0, SeqCst);
                c.seq.fetch_add(salt, SeqCst);
                c.evented.store(1, SeqCst);
                c.rung_from.store(salt, SeqCst);
            }
        }
    }

    /// Wake whoever waits at `door` (nothing but an atomic add when nobody sleeps there).
    pub fn ring(&self, door: Door) {
        if let Some(c) = self.cell(door) {
            if notes_ringer(door) {
                c.rung_from.store(this_cpu(), SeqCst);
            }
            c.seq.fetch_add(1, SeqCst);
            if c.waiters.load(SeqCst) != 0 {
                // The kernel reads the count as an int: u32::MAX would be -1, one waiter.
                let _ = futex::wake(&c.seq, futex::Flags::empty(), i32::MAX as u32);
            }
        }
    }

    /// Whether `door`'s owner also waits on the iceoryx2 event.
    pub fn evented(&self, door: Door) -> bool {
        self.cell(door).is_some_and(|c| c.evented.load(SeqCst) != 0)
    }

    /// Say that `door`'s owner waits on the iceoryx2 event (a `WaitSet`).
    pub fn wait_by_event(&self, door: Door) {
        if let Some(c) = self.cell(door) {
            c.evented.store(1, SeqCst);
        }
    }

    /// Whether agents wait at everyone's door too (the world then rings it for all).
    pub fn broadcast(&self) -> bool {
        self.0.broadcast
    }

    /// A waiter at `door` (an agent's: also at everyone's door, where the kernel allows).
    pub fn waiter(&self, door: Door) -> Waiter {
        let seq = |d: Door| self.cell(d).map_or(0, |c| c.seq.load(SeqCst));
        let also_everyone = self.0.broadcast && matches!(door, Door::Slot(_));
        Waiter {
            bells: self.clone(),
            door,
            seen: seq(door),
            everyone: also_everyone.then(|| seq(Door::Everyone)),
            reply_polls: Polls::default(),
            polling: None,
            idle_polls: Polls::default(),
        }
    }
}

/// How long a process that waits for a reply due at once polls, yielding, before it sleeps.
const POLL_WINDOW: Duration = Duration::from_micros(150);
/// How long a process with nothing to do polls, yielding, before it sleeps ([`Waiter::idle`]).
const IDLE_POLL: Duration = Duration::from_micros(200);
/// After a poll that did not pay, this many replies are waited for without one.
const SKIP_POLLS: u32 = 64;

/// Polls made while they pay: after one that did not, the next `SKIP_POLLS` waits sleep at
/// once (the rule of [`Waiter::poll_window`] and [`Waiter::idle`]).
#[derive(Debug, Default)]
struct Polls {
    skip: u32,
}

impl Polls {
    /// Until when to poll (`len` from now), or None to sleep at once.
    fn window(&mut self, len: Duration) -> Option<Instant> {
        if self.skip > 0 {
            self.skip -= 1;
            return None;
        }
        Some(Instant::now() + len)
    }

    /// A poll did not pay.
    fn missed(&mut self) {
        self.skip = SKIP_POLLS;
    }
}

/// One process's wait at its door: level-triggered like an iceoryx2 listener that is drained
/// at every wake, since a ring after the last wait returned ends the next one at once.
pub struct Waiter {
    bells: Bells,
    door: Door,
    seen: u32,
    /// What was last seen at everyone's door, when this waiter waits there too.
    everyone: Option<u32>,
    /// Polls for replies ([`Waiter::poll_window`]).
    reply_polls: Polls,
    /// [`Waiter::idle`]: until when the current poll runs, if one does.
    polling: Option<Instant>,
    /// Polls between work ([`Waiter::idle`]).
    idle_polls: Polls,
}

impl Waiter {
    /// Block until a ring (since the last wait returned), a signal, or `timeout`.
    pub fn wait(&mut self, timeout: Duration) {
        let Some(c) = self.bells.cell(self.door) else {
            std::thread::sleep(timeout);
            return;
        };
        let all = self
            .everyone
            .and_then(|seen| Some((self.bells.cell(Door::Everyone)?, seen)));
        c.waiters.fetch_add(1, SeqCst);
        if let Some((a, _)) = all {
            a.waiters.fetch_add(1, SeqCst);
        }
        let now = c.seq.load(SeqCst);
        let now_all = all.map(|(a, _)| a.seq.load(SeqCst));
        let quiet = now == self.seen && all.is_none_or(|(_, seen)| now_all == Some(seen));
        if quiet {
            // Woken, timed out, interrupted, or a word moved first: all mean "look".
            match (all, now_all) {
                (Some((a, _)), Some(na)) => {
                    let _ = wait_either(&c.seq, now, &a.seq, na, timeout);
                }
                _ => {
                    let ts = futex::Timespec {
                        tv_sec: timeout.as_secs() as i64,
                        tv_nsec: i64::from(timeout.subsec_nanos()),
                    };
                    let _ = futex::wait(&c.seq, futex::Flags::empty(), now, Some(&ts));
                }
            }
        }
        c.waiters.fetch_sub(1, SeqCst);
        self.seen = c.seq.load(SeqCst);
        if let Some((a, _)) = all {
            a.waiters.fetch_sub(1, SeqCst);
            self.everyone = Some(a.seq.load(SeqCst));
        }
    }

    /// Before sleeping for a reply that is due at once: until when to poll for it, giving
    /// the CPU away between looks (`sched_yield`), or None to sleep at once. Where the peer
    /// shares this CPU it answers in the slice given away, and its ring finds nobody asleep;
    /// where it runs on another, the reply is seen without this CPU halting (on a VM a halted
    /// vCPU takes ~30 us to wake, each way). With many runnable processes a yield instead
    /// queues the caller behind them, so polls are only made while they pay (the reply came
    /// within `POLL_WINDOW`); after one that did not, the next `SKIP_POLLS` replies are
    /// waited for asleep at once.
    pub fn poll_window(&mut self) -> Option<Instant> {
        self.reply_polls.window(POLL_WINDOW)
    }

    /// The caller found work: a poll under way paid (see [`Waiter::idle`]).
    pub fn busy(&mut self) {
        self.polling = None;
    }

    /// The caller found nothing to do: give the CPU away and come back to look (within
    /// `IDLE_POLL` of the last work), or sleep until a ring or `timeout`. As with
    /// [`Waiter::poll_window`], polls are made while they pay: the next work came within the
    /// window (the caller says so with [`Waiter::busy`]); after one that did not, the next
    /// `SKIP_POLLS` waits sleep at once. Between the phases of a small mission this keeps
    /// both CPUs from halting (a halted vCPU takes ~30 us to wake, each phase and each way);
    /// with hundreds of processes the yields queue behind others, miss, and stop.
    pub fn idle(&mut self, timeout: Duration) {
        match self.polling {
            // Rung last from this CPU: whoever rang needs it, so give it away by sleeping.
            None if self.rung_from_here() => self.wait(timeout),
            None => match self.idle_polls.window(IDLE_POLL) {
                Some(until) => {
                    self.polling = Some(until);
                    std::thread::yield_now();
                }
                None => self.wait(timeout),
            },
            Some(until) if Instant::now() < until => std::thread::yield_now(),
            Some(_) => {
                self.polling = None;
                self.idle_polls.missed();
                self.wait(timeout);
            }
        }
    }

    /// Whether the last ring at this door came from the CPU this process runs on.
    fn rung_from_here(&self) -> bool {
        notes_ringer(self.door)
            && self
                .bells
                .cell(self.door)
                .is_some_and(|c| c.rung_from.load(SeqCst) == this_cpu())
    }

    /// The poll window of [`Waiter::poll_window`] passed without the reply.
    pub fn poll_missed(&mut self) {
        self.reply_polls.missed();
    }
}

/// A way to wake one process: its bell, and its iceoryx2 event for when it waits on that.
pub struct Bell {
    bells: Bells,
    door: Door,
    event: Option<Notifier<S>>,
}

impl Bell {
    pub fn new(bells: Bells, door: Door, event: Option<Notifier<S>>) -> Self {
        Bell { bells, door, event }
    }

    /// Whether this bell also notifies an iceoryx2 event.
    pub fn has_event(&self) -> bool {
        self.event.is_some()
    }

    /// Notify `event` too from now on.
    pub fn set_event(&mut self, event: Notifier<S>) {
        self.event = Some(event);
    }

    /// Whether the door's owner waits on its iceoryx2 event.
    pub fn evented(&self) -> bool {
        self.bells.evented(self.door)
    }

    /// Wake the process (a dead one's wait is gone: the deadline tells who is missing).
    pub fn ring(&self) {
        self.bells.ring(self.door);
        if let Some(e) = &self.event
            && self.bells.evented(self.door)
        {
            let _ = e.notify();
        }
    }
}

/// One `futex_waitv` on two words, each expected at its value, until `timeout` from now.
fn wait_either(
    a: &AtomicU32,
    va: u32,
    b: &AtomicU32,
    vb: u32,
    timeout: Duration,
) -> rustix::io::Result<usize> {
    let now = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
    let end = Duration::new(now.tv_sec as u64, now.tv_nsec as u32).saturating_add(timeout);
    let ts = futex::Timespec {
        tv_sec: end.as_secs() as i64,
        tv_nsec: i64::from(end.subsec_nanos()),
    };
    let word = |w: &AtomicU32, v: u32| {
        let mut x = futex::Wait::new();
        x.val = u64::from(v);
        x.uaddr = futex::WaitPtr::new(w.as_ptr().cast());
        x.flags = futex::WaitFlags::SIZE_U32;
        x
    };
    futex::waitv(
        &[word(a, va), word(b, vb)],
        futex::WaitvFlags::empty(),
        Some(&ts),
        futex::ClockId::Monotonic,
    )
}

/// Whether this kernel has `futex_waitv`: a wait on a word that does not hold the value
/// expected returns at once, with EAGAIN, where it does.
fn waitv_works() -> bool {
    let w = AtomicU32::new(1);
    matches!(
        wait_either(&w, 0, &w, 0, Duration::from_millis(1)),
        Err(rustix::io::Errno::AGAIN)
    )
}

fn map(file: &std::fs::File, path: &Path, len: usize, cells: usize) -> Result<Map, ShmError> {
    Ok(Map {
        mem: Shared::map(file, path, len)?,
        cells,
        broadcast: false,
        path: path.to_path_buf(),
        ino: 0,
    })
}

fn inode(path: &Path) -> std::io::Result<u64> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).map(|m| m.ino())
}

fn cached(path: &Path, ino: u64) -> Option<Arc<Map>> {
    let mut mapped = MAPPED.lock().unwrap_or_else(|e| e.into_inner());
    mapped.retain(|w| w.strong_count() > 0);
    mapped
        .iter()
        .filter_map(Weak::upgrade)
        .find(|m| m.path == path && m.ino == ino)
}

fn remember(m: &Arc<Map>) {
    let mut mapped = MAPPED.lock().unwrap_or_else(|e| e.into_inner());
    mapped.push(Arc::downgrade(m));
}

#[cfg(test)]
#[path = "bells_tests.rs"]
mod tests;
