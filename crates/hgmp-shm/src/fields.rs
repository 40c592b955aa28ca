//! The team's frontier field in shared memory: the world computes it once a tick from the
//! board's shares and every hunter process reads the few entries around itself, instead of each
//! of hundreds of hunters searching its own copy of the same map (`docs/architecture.md`, "The
//! shared frontier field").
//!
//! A small file beside iceoryx2's (`<iceoryx2 root>/field`) with two slots, tick `t` in slot
//! `t % 2`, each with the field's distances and labels (`hgmp_model::frontier::FrontierField`),
//! the tick, and the digest of the map it was computed from (`MapDigest`, every update since
//! the map was empty). A hunter uses a slot only for its own map's digest at that tick, so a
//! hunter whose map differs (it joined late, missed a share) searches its own map, and the
//! answer is the same either way. Slots are written under a sequence number (odd while being
//! written) that a reader compares before and after reading: what it read while the world
//! rewrote the slot (a reader two ticks late) is thrown away, and it searches instead.

use crate::env::MissionEnv;
use crate::error::ShmError;
use crate::mapping::Shared;
use hgmp_model::frontier::{FrontierField, MapDigest, SharedField, nearest_in};
use hgmp_model::grid::{Grid, Tile};
use hgmp_model::search::Found;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

const MAGIC: u64 = u64::from_le_bytes(*b"hgmpfild");
const VERSION: u32 = 1;
const HEADER: usize = 64;
const SLOT_HEADER: usize = 64;

/// A slot's header.
#[repr(C)]
struct Slot {
    seq: AtomicU64,
    tick: AtomicU32,
    _pad: u32,
    digest: [AtomicU64; 2],
}

struct Mapping {
    mem: Shared,
    tiles: usize,
}

fn slot_len(tiles: usize) -> usize {
    (SLOT_HEADER + tiles * 12).next_multiple_of(64)
}

fn path_of(env: &MissionEnv) -> PathBuf {
    env.iox_root.join("field")
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> ShmError {
    move |e| ShmError::io(what, e)
}

impl Mapping {
    fn new(file: &std::fs::File, path: &Path, len: usize, tiles: usize) -> Result<Self, ShmError> {
        Ok(Mapping {
            mem: Shared::map(file, path, len)?,
            tiles,
        })
    }

    fn slot(&self, tick: u32) -> (&Slot, *mut u8) {
        let at = HEADER + (tick % 2) as usize * slot_len(self.tiles);
        // SAFETY: both slots lie in the mapping (its length was checked against `tiles`).
        unsafe {
            let base = self.mem.base().add(at);
            (&*base.cast::<Slot>(), base.add(SLOT_HEADER))
        }
    }
}

/// The world's side: writes a field a tick.
pub struct FieldWriter(Mapping);

impl FieldWriter {
    /// Make the field file for a grid of `tiles` tiles (the world, before any agent starts).
    pub fn create(env: &MissionEnv, tiles: usize) -> Result<Self, ShmError> {
        let path = path_of(env);
        let len = HEADER + 2 * slot_len(tiles);
        let (file, tmp) = crate::mapping::create_new(&env.iox_root, &path, len)?;
        let m = Mapping::new(&file, &path, len, tiles)?;
        // SAFETY: the header lies in the mapping; nobody else has the file yet.
        unsafe {
            let h = m.mem.base();
            std::ptr::write_unaligned(h.add(8).cast::<u32>(), VERSION);
            std::ptr::write_unaligned(h.add(12).cast::<u32>(), tiles as u32);
            (*h.cast::<AtomicU64>()).store(MAGIC, Ordering::SeqCst);
        }
        for t in 0..2 {
            m.slot(t).0.tick.store(u32::MAX, Ordering::SeqCst);
        }
        std::fs::rename(&tmp, &path).map_err(io(format!("renaming {}", tmp.display())))?;
        Ok(FieldWriter(m))
    }

    /// Publish tick `tick`'s field of the map with `digest`.
    pub fn publish(&self, tick: u32, digest: MapDigest, field: &FrontierField) {
        let (dist, label) = field.parts();
        let n = self.0.tiles;
        if dist.len() != n || label.len() != n {
            return;
        }
        let (slot, data) = self.0.slot(tick);
        slot.seq.fetch_add(1, Ordering::AcqRel);
        std::sync::atomic::fence(Ordering::Release);
        slot.tick.store(tick, Ordering::Relaxed);
        slot.digest[0].store(digest.0, Ordering::Relaxed);
        slot.digest[1].store(digest.1, Ordering::Relaxed);
        // SAFETY: the slot holds `n` distances then `n` labels; readers check the sequence.
        unsafe {
            std::ptr::copy_nonoverlapping(dist.as_ptr().cast::<u8>(), data, n * 8);
            std::ptr::copy_nonoverlapping(label.as_ptr().cast::<u8>(), data.add(n * 8), n * 4);
        }
        slot.seq.fetch_add(1, Ordering::Release);
    }
}

/// An agent's side: the model asks it (`SharedField`).
pub struct FieldReader(Mapping);

impl std::fmt::Debug for FieldReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FieldReader({} tiles)", self.0.tiles)
    }
}

impl FieldReader {
    /// Open the mission's field file, if the world made one.
    pub fn open(env: &MissionEnv) -> Result<Option<Self>, ShmError> {
        let path = path_of(env);
        let file = match std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&path)
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(ShmError::io(format!("opening {}", path.display()), e)),
        };
        let len = file
            .metadata()
            .map_err(io(format!("reading {}", path.display())))?
            .len() as usize;
        let bad = || ShmError::Field { path: path.clone() };
        if len < HEADER {
            return Err(bad());
        }
        let mut m = Mapping::new(&file, &path, len, 0)?;
        // SAFETY: the header lies in the mapping (len >= HEADER).
        let (magic, version, tiles) = unsafe {
            let h = m.mem.base();
            (
                (*h.cast::<AtomicU64>()).load(Ordering::SeqCst),
                std::ptr::read_unaligned(h.add(8).cast::<u32>()),
                std::ptr::read_unaligned(h.add(12).cast::<u32>()) as usize,
            )
        };
        if magic != MAGIC || version != VERSION || HEADER + 2 * slot_len(tiles) > len {
            return Err(bad());
        }
        m.tiles = tiles;
        Ok(Some(FieldReader(m)))
    }
}

impl SharedField for FieldReader {
    fn nearest(
        &self,
        grid: &Grid,
        tick: u32,
        digest: MapDigest,
        from: Tile,
    ) -> Option<Option<Found>> {
        let n = self.0.tiles;
        if n != grid.len() {
            return None;
        }
        let (slot, data) = self.0.slot(tick);
        let before = slot.seq.load(Ordering::Acquire);
        if before % 2 == 1
            || slot.tick.load(Ordering::Relaxed) != tick
            || slot.digest[0].load(Ordering::Relaxed) != digest.0
            || slot.digest[1].load(Ordering::Relaxed) != digest.1
        {
            return None;
        }
        // SAFETY: the slot holds `n` distances (8-aligned: the slot starts on 64 bytes) then
        // `n` labels; whatever they hold, `nearest_in` only compares and returns them, and the
        // answer is kept only if the sequence number did not move meanwhile.
        let answer = unsafe {
            let dist = std::slice::from_raw_parts(data.cast::<f64>(), n);
            let label = std::slice::from_raw_parts(data.add(n * 8).cast::<Tile>(), n);
            nearest_in(dist, label, grid, from)
        };
        std::sync::atomic::fence(Ordering::Acquire);
        if slot.seq.load(Ordering::Relaxed) == before {
            answer
        } else {
            None
        }
    }
}

#[cfg(test)]
#[path = "fields_tests.rs"]
mod tests;
