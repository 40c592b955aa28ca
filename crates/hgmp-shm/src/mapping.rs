//! A shared mapping of a whole file: the bells (`bells.rs`) and the frontier field
//! (`fields.rs`), small files of the mission's beside iceoryx2's.

use crate::error::ShmError;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

/// `len` bytes of a file, mapped shared, read and write; unmapped when dropped.
pub(crate) struct Shared {
    ptr: NonNull<u8>,
    len: usize,
}

// SAFETY: the mapping is plain memory shared with other processes; its users reach it through
// atomics, or (the field's entries) between two reads of an atomic that must agree.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    pub(crate) fn map(file: &std::fs::File, path: &Path, len: usize) -> Result<Self, ShmError> {
        use rustix::mm::{MapFlags, ProtFlags, mmap};
        // SAFETY: a fresh shared mapping of the whole file.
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
        .map_err(|e| ShmError::io(format!("mapping {}", path.display()), e.into()))?;
        Ok(Shared {
            ptr: NonNull::new(ptr.cast()).expect("mmap never returns null on success"),
            len,
        })
    }

    /// The first byte of the mapping.
    pub(crate) fn base(&self) -> *mut u8 {
        self.ptr.as_ptr()
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: `ptr` and `len` are the mapping made in `map`, unmapped once.
        unsafe {
            let _ = rustix::mm::munmap(self.ptr.as_ptr().cast(), self.len);
        }
    }
}

/// A new file of `len` bytes in `dir` (made if missing), to be renamed to `path` once written,
/// so that a process still holding an older file of that name never sees it change: the file
/// and its temporary name.
pub(crate) fn create_new(
    dir: &Path,
    path: &Path,
    len: usize,
) -> Result<(std::fs::File, PathBuf), ShmError> {
    let io = |what: String| move |e| ShmError::io(what, e);
    std::fs::create_dir_all(dir).map_err(io(format!("creating {}", dir.display())))?;
    let tmp = path.with_extension(format!("{}.new", std::process::id()));
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(true)
        .open(&tmp)
        .map_err(io(format!("creating {}", tmp.display())))?;
    file.set_len(len as u64)
        .map_err(io(format!("sizing {}", tmp.display())))?;
    Ok((file, tmp))
}
