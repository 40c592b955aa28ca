//! Doorbells: how the processes of a mission wake each other. One futex word per process (cell
//! 0 the world, cell `1 + slot` an agent) in a small shared-memory file beside iceoryx2's
//! (`<iceoryx2 root>/bells`, so in `/dev/shm` and removed with the mission). A ring bumps the
//! cell's sequence and makes a `FUTEX_WAKE` only when somebody sleeps on it; a wait is one
//! `FUTEX_WAIT` with a timeout. iceoryx2 0.10's events (a Unix datagram socket per listener)
//! cost 8 system calls a side for the same (BENCHMARKS.md, "Wake-ups through futexes").
//!
//! Processes that block on iceoryx2 `WaitSet`s instead (the Zenoh bridge's proxies of remote
//! agents, the remote host's stand-in for the world) mark their cell *evented*: a [`Bell`]
//! then also notifies the cell's iceoryx2 event. Every wait has a timeout and callers look at
//! their ports after it, so a process that scribbles on the file (it is the mission's, like
//! iceoryx2's own segments) can cost wake-ups, never a message.

use crate::env::MissionEnv;
use crate::error::IpcError;
use crate::services::S;
use iceoryx2::port::notifier::Notifier;
use rustix::thread::futex;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, Ordering::SeqCst};
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, Instant};

const MAGIC: u64 = u64::from_le_bytes(*b"hgmpbell");
const VERSION: u32 = 1;
/// A cell a cache line, so that rings of different processes do not share one.
const CELL: usize = 64;
const HEADER: usize = 64;

/// Who a bell wakes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Door {
    World,
    Slot(u32),
}

impl Door {
    fn cell(self) -> usize {
        match self {
            Door::World => 0,
            Door::Slot(s) => 1 + s as usize,
        }
    }

    /// The iceoryx2 event service of the same process.
    pub fn event_name(self) -> String {
        match self {
            Door::World => "ev/world".into(),
            Door::Slot(s) => format!("ev/{s}"),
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
}

struct Map {
    ptr: NonNull<u8>,
    len: usize,
    cells: usize,
    path: PathBuf,
    ino: u64,
}

// SAFETY: the mapping is only reached through atomics.
unsafe impl Send for Map {}
unsafe impl Sync for Map {}

impl Drop for Map {
    fn drop(&mut self) {
        // SAFETY: `ptr` and `len` are the mapping made in `map`, unmapped once.
        unsafe {
            let _ = rustix::mm::munmap(self.ptr.as_ptr().cast(), self.len);
        }
    }
}

/// The mission's bells file, mapped (one mapping per file and process, shared by clones).
#[derive(Clone)]
pub struct Bells(Arc<Map>);

impl std::fmt::Debug for Bells {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Bells({}, {} cells)", self.0.path.display(), self.0.cells)
    }
}

fn path_of(env: &MissionEnv) -> PathBuf {
    env.iox_root.join("bells")
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> IpcError {
    move |e| IpcError::io(what, e)
}

/// The mappings this process holds, so that every bell of a process shares one.
static MAPPED: Mutex<Vec<Weak<Map>>> = Mutex::new(Vec::new());

impl Bells {
    /// Make the bells file of a mission of `agents` agents (the world, before any agent may
    /// ring). Written under another name and renamed, so that a process still holding an
    /// older file of the same name never sees it shrink.
    pub fn create(env: &MissionEnv, agents: usize) -> Result<Bells, IpcError> {
        let path = path_of(env);
        std::fs::create_dir_all(&env.iox_root)
            .map_err(io(format!("creating {}", env.iox_root.display())))?;
        let tmp = path.with_extension(format!("{}.new", std::process::id()));
        let cells = agents + 1;
        let len = HEADER + cells * CELL;
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)
            .map_err(io(format!("creating {}", tmp.display())))?;
        file.set_len(len as u64)
            .map_err(io(format!("sizing {}", tmp.display())))?;
        let mut map = map(&file, &path, len, cells)?;
        // SAFETY: the header lies in the mapping; nobody else has the file yet.
        unsafe {
            let h = map.ptr.as_ptr();
            std::ptr::write_unaligned(h.add(8).cast::<u32>(), VERSION);
            std::ptr::write_unaligned(h.add(12).cast::<u32>(), cells as u32);
            (*h.cast::<std::sync::atomic::AtomicU64>()).store(MAGIC, SeqCst);
        }
        std::fs::rename(&tmp, &path).map_err(io(format!("renaming {}", tmp.display())))?;
        map.ino = inode(&path).unwrap_or(0);
        let arc = Arc::new(map);
        remember(&arc);
        Ok(Bells(arc))
    }

    /// Open the mission's bells file, waiting for the world to make it until `deadline`.
    pub fn open(env: &MissionEnv, deadline: Instant) -> Result<Bells, IpcError> {
        let path = path_of(env);
        loop {
            match Self::try_open(&path) {
                Ok(b) => return Ok(b),
                Err(e) if Instant::now() >= deadline => return Err(e),
                Err(_) => std::thread::sleep(Duration::from_millis(1)),
            }
        }
    }

    fn try_open(path: &Path) -> Result<Bells, IpcError> {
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
        let bad = |why: &str| IpcError::Bells {
            path: path.to_path_buf(),
            why: why.into(),
        };
        if len < HEADER + CELL {
            return Err(bad("shorter than one cell"));
        }
        let mut map = map(&file, path, len, 0)?;
        // SAFETY: the header lies in the mapping (len >= HEADER).
        let (magic, version, cells) = unsafe {
            let h = map.ptr.as_ptr();
            (
                (*h.cast::<std::sync::atomic::AtomicU64>()).load(SeqCst),
                std::ptr::read_unaligned(h.add(8).cast::<u32>()),
                std::ptr::read_unaligned(h.add(12).cast::<u32>()) as usize,
            )
        };
        if magic != MAGIC || version != VERSION {
            return Err(bad("no magic number or another version"));
        }
        if HEADER + cells * CELL > len {
            return Err(bad("its header counts more cells than it holds"));
        }
        map.cells = cells;
        map.ino = ino;
        let arc = Arc::new(map);
        remember(&arc);
        Ok(Bells(arc))
    }

    fn cell(&self, door: Door) -> Option<&Cell> {
        self.cell_at(door.cell())
    }

    fn cell_at(&self, i: usize) -> Option<&Cell> {
        // SAFETY: cell `i` lies in the mapping (checked), which lives as long as `self`.
        (i < self.0.cells)
            .then(|| unsafe { &*self.0.ptr.as_ptr().add(HEADER + i * CELL).cast::<Cell>() })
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
            }
        }
    }

    /// Wake whoever waits at `door` (nothing but an atomic add when nobody sleeps there).
    pub fn ring(&self, door: Door) {
        if let Some(c) = self.cell(door) {
            c.seq.fetch_add(1, SeqCst);
            if c.waiters.load(SeqCst) != 0 {
                let _ = futex::wake(&c.seq, futex::Flags::empty(), u32::MAX);
            }
        }
    }

    /// Whether `door`'s owner also waits on the iceoryx2 event.
    pub fn evented(&self, door: Door) -> bool {
        self.cell(door)
            .is_some_and(|c| c.evented.load(SeqCst) != 0)
    }

    /// Say that `door`'s owner waits on the iceoryx2 event (a `WaitSet`).
    pub fn wait_by_event(&self, door: Door) {
        if let Some(c) = self.cell(door) {
            c.evented.store(1, SeqCst);
        }
    }

    /// A waiter at `door`.
    pub fn waiter(&self, door: Door) -> Waiter {
        let seen = self.cell(door).map_or(0, |c| c.seq.load(SeqCst));
        Waiter {
            bells: self.clone(),
            door,
            seen,
            skip_yields: 0,
        }
    }
}

/// A yield paid if it returned within this long with the answer there.
const QUICK_YIELD: Duration = Duration::from_micros(20);
/// After a yield that did not pay, this many replies are waited for without one.
const SKIP_YIELDS: u32 = 64;

/// One process's wait at its door: level-triggered like an iceoryx2 listener that is drained
/// at every wake, since a ring after the last wait returned ends the next one at once.
pub struct Waiter {
    bells: Bells,
    door: Door,
    seen: u32,
    /// Replies still to wait for without a yield first (see [`Waiter::yield_once`]).
    skip_yields: u32,
}

impl Waiter {
    /// Block until a ring (since the last wait returned), a signal, or `timeout`.
    pub fn wait(&mut self, timeout: Duration) {
        let Some(c) = self.bells.cell(self.door) else {
            std::thread::sleep(timeout);
            return;
        };
        c.waiters.fetch_add(1, SeqCst);
        let now = c.seq.load(SeqCst);
        if now == self.seen {
            let ts = futex::Timespec {
                tv_sec: timeout.as_secs() as i64,
                tv_nsec: i64::from(timeout.subsec_nanos()),
            };
            // Woken, timed out, interrupted, or the word moved first: all mean "look".
            let _ = futex::wait(&c.seq, futex::Flags::empty(), now, Some(&ts));
        }
        c.waiters.fetch_sub(1, SeqCst);
        self.seen = c.seq.load(SeqCst);
    }

    pub fn door(&self) -> Door {
        self.door
    }

    /// Before sleeping for a reply that is due at once: give the CPU away once, so that a
    /// peer on this CPU answers in this slice and its ring finds nobody asleep (on one CPU a
    /// round trip then costs three system calls, not four). With many runnable processes a
    /// yield instead queues the caller behind them: so it is only taken while yields pay
    /// (the answer was there within `QUICK_YIELD`, [`Waiter::yield_paid`]); after one that
    /// did not, the next `SKIP_YIELDS` replies are waited for at once. Some(whether the
    /// yield returned quickly), or None when no yield was taken.
    pub fn yield_once(&mut self) -> Option<bool> {
        if self.skip_yields > 0 {
            self.skip_yields -= 1;
            return None;
        }
        let t = Instant::now();
        std::thread::yield_now();
        Some(t.elapsed() < QUICK_YIELD)
    }

    /// What came of the last [`Waiter::yield_once`]: it paid if it was quick and the answer
    /// was there right after it.
    pub fn yield_paid(&mut self, paid: bool) {
        if !paid {
            self.skip_yields = SKIP_YIELDS;
        }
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

fn map(file: &std::fs::File, path: &Path, len: usize, cells: usize) -> Result<Map, IpcError> {
    use rustix::mm::{MapFlags, ProtFlags, mmap};
    // SAFETY: a fresh shared mapping of the whole file; reached only through atomics.
    let ptr = unsafe {
        mmap(
            std::ptr::null_mut(),
            len,
            ProtFlags::READ | ProtFlags::WRITE,
            MapFlags::SHARED,
            file,
            0,
        )
    }
    .map_err(|e| IpcError::io(format!("mapping {}", path.display()), e.into()))?;
    Ok(Map {
        ptr: NonNull::new(ptr.cast()).expect("mmap never returns null on success"),
        len,
        cells,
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
mod tests {
    use super::*;

    fn env() -> (tempfile::TempDir, MissionEnv) {
        let root = tempfile::tempdir().unwrap();
        let env = MissionEnv::in_root(&crate::env::unique_name(), root.path()).unwrap();
        (root, env)
    }

    #[test]
    fn a_ring_before_the_wait_ends_it_at_once_and_a_quiet_wait_times_out() {
        let (_root, env) = env();
        let made = Bells::create(&env, 2).unwrap();
        let opened = Bells::open(&env, Instant::now()).unwrap();
        let mut w = made.waiter(Door::Slot(1));
        opened.ring(Door::Slot(1));
        let t = Instant::now();
        w.wait(Duration::from_secs(5));
        assert!(t.elapsed() < Duration::from_secs(1));
        let t = Instant::now();
        w.wait(Duration::from_millis(30));
        assert!(t.elapsed() >= Duration::from_millis(25));
        // Another door's ring does not end this one's wait.
        opened.ring(Door::World);
        let t = Instant::now();
        w.wait(Duration::from_millis(30));
        assert!(t.elapsed() >= Duration::from_millis(25));
        env.cleanup();
        assert!(!env.iox_root.exists());
    }

    #[test]
    fn a_sleeper_is_woken_by_another_thread_and_doors_out_of_range_do_nothing() {
        let (_root, env) = env();
        let b = Bells::create(&env, 1).unwrap();
        let mut w = b.waiter(Door::World);
        let ringer = b.clone();
        let t = Instant::now();
        let h = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            ringer.ring(Door::World);
        });
        w.wait(Duration::from_secs(10));
        assert!(t.elapsed() < Duration::from_secs(5));
        h.join().unwrap();
        b.ring(Door::Slot(7));
        assert!(!b.evented(Door::Slot(7)));
        b.wait_by_event(Door::Slot(0));
        assert!(b.evented(Door::Slot(0)) && !b.evented(Door::World));
        env.cleanup();
    }

    #[test]
    fn a_file_that_is_not_a_bells_file_is_named() {
        let (_root, env) = env();
        std::fs::create_dir_all(&env.iox_root).unwrap();
        std::fs::write(path_of(&env), vec![7u8; 4096]).unwrap();
        let e = Bells::open(&env, Instant::now()).unwrap_err().to_string();
        assert!(e.contains("bells") && e.contains("version"), "{e}");
        env.cleanup();
    }
}
