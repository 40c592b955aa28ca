//! A mission name belongs to one running world: `$HGMP_RUNTIME_DIR/NAME.lock`, locked
//! (`flock`) for the world's lifetime and holding its pid. A second world of the same name is
//! refused before it touches a service or a file of the mission, naming the running one; the
//! lock goes with the process, however it ends, so a crashed world never blocks its name.

use crate::error::ShmError;
use nix::fcntl::{Flock, FlockArg};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// The lock of a mission name, held until dropped (the file is removed then).
#[derive(Debug)]
pub struct MissionLock {
    path: PathBuf,
    file: Option<Flock<File>>,
}

/// Where the lock of mission `name` lives.
pub(crate) fn lock_path(root: &Path, name: &str) -> PathBuf {
    root.join(format!("{name}.lock"))
}

fn busy(name: &str, path: &Path) -> ShmError {
    let mut text = String::new();
    let _ = File::open(path).and_then(|mut f| f.read_to_string(&mut text));
    ShmError::MissionRunning {
        name: name.to_owned(),
        pid: text.trim().parse().ok(),
    }
}

impl MissionLock {
    /// Take the name `name` under `root`, or say who has it.
    pub fn acquire(root: &Path, name: &str) -> Result<MissionLock, ShmError> {
        std::fs::create_dir_all(root)
            .map_err(|e| ShmError::io(format!("creating {}", root.display()), e))?;
        let path = lock_path(root, name);
        // A lock file removed by its last owner between our open and our lock is not the lock
        // any more: try again with the file now at the path.
        for _ in 0..16 {
            let file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| ShmError::io(format!("opening {}", path.display()), e))?;
            let mut locked = match Flock::lock(file, FlockArg::LockExclusiveNonblock) {
                Ok(l) => l,
                Err((_, nix::errno::Errno::EWOULDBLOCK)) => return Err(busy(name, &path)),
                Err((_, e)) => {
                    return Err(ShmError::io(
                        format!("locking {}", path.display()),
                        std::io::Error::from(e),
                    ));
                }
            };
            let same = match (locked.metadata(), std::fs::metadata(&path)) {
                (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
                _ => false,
            };
            if !same {
                continue;
            }
            let written = locked
                .set_len(0)
                .and_then(|_| locked.rewind())
                .and_then(|_| write!(locked, "{}", std::process::id()))
                .and_then(|_| locked.flush());
            written.map_err(|e| ShmError::io(format!("writing {}", path.display()), e))?;
            return Ok(MissionLock {
                path,
                file: Some(locked),
            });
        }
        Err(busy(name, &path))
    }

    /// Remove the lock file of `name` if no process holds it (its world died without removing
    /// it). A lock held by a live world, in this process or another, is left alone.
    pub(crate) fn remove_stale(root: &Path, name: &str) {
        let path = lock_path(root, name);
        let Ok(file) = OpenOptions::new().read(true).write(true).open(&path) else {
            return;
        };
        let mine = {
            let mut text = String::new();
            let _ = File::open(&path).and_then(|mut f| f.read_to_string(&mut text));
            text.trim().parse::<u32>().ok() == Some(std::process::id())
        };
        if mine {
            return;
        }
        if let Ok(locked) = Flock::lock(file, FlockArg::LockExclusiveNonblock) {
            let _ = std::fs::remove_file(&path);
            drop(locked);
        }
    }

    /// Whether the name is free now (nothing is taken: for a launcher's early check).
    pub fn check_free(root: &Path, name: &str) -> Result<(), ShmError> {
        let path = lock_path(root, name);
        let Ok(file) = OpenOptions::new().read(true).write(true).open(&path) else {
            return Ok(());
        };
        match Flock::lock(file, FlockArg::LockExclusiveNonblock) {
            Ok(_) => Ok(()),
            Err((_, nix::errno::Errno::EWOULDBLOCK)) => Err(busy(name, &path)),
            Err(_) => Ok(()),
        }
    }
}

impl Drop for MissionLock {
    fn drop(&mut self) {
        // Remove the file while still holding the lock, so that no one locks a file that is
        // about to go (see `acquire`).
        let _ = std::fs::remove_file(&self.path);
        drop(self.file.take());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_has_one_owner_and_is_free_again_after() {
        let root = tempfile_dir();
        let a = MissionLock::acquire(&root, "m").unwrap();
        let e = MissionLock::acquire(&root, "m").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains(&format!("pid {}", std::process::id())),
            "{text}"
        );
        assert!(MissionLock::check_free(&root, "m").is_err());
        assert!(MissionLock::check_free(&root, "other").is_ok());
        drop(a);
        assert!(!lock_path(&root, "m").exists());
        MissionLock::check_free(&root, "m").unwrap();
        let b = MissionLock::acquire(&root, "m").unwrap();
        drop(b);
        std::fs::remove_dir_all(&root).unwrap();
    }

    fn tempfile_dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("hgmp-lock-test-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }
}
