//! A mission name belongs to one running world: `$HGMP_RUNTIME_DIR/NAME.lock` and, where its
//! shared memory lives (`/dev/shm`), `PREFIXlock` beside it, both locked (`flock`) for the
//! world's lifetime and holding its pid. A second world of the name, in this runtime folder or
//! another, is refused before it touches a service or a file of the mission; the locks go with
//! the process, however it ends. A cleaner of dead missions holds the same locks while it
//! removes their files (`for_cleaning`), so a world never starts in what is being removed: one
//! that finds a cleaner there waits for it.

use crate::error::ShmError;
use nix::fcntl::{Flock, FlockArg};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What a cleaner writes in the locks it holds, instead of a world's pid.
const CLEANER: &str = "clean";

/// How long a world or a launcher waits for a cleaner that holds its name (a cleaner holds it
/// for the few milliseconds of removing a dead mission's files).
const CLEANER_WAIT: Duration = Duration::from_secs(5);

/// The locks of a mission name, held until dropped (their files are removed then).
#[derive(Debug)]
pub struct MissionLock {
    /// The runtime folder's lock, then the shared memory's (if there is a `/dev/shm`).
    held: Vec<Held>,
}

/// One lock file, locked.
#[derive(Debug)]
struct Held {
    path: PathBuf,
    file: Option<Flock<File>>,
}

impl Drop for Held {
    fn drop(&mut self) {
        // Remove the file while still holding the lock, so that no one locks a file that is
        // about to go (see `try_lock`).
        let _ = std::fs::remove_file(&self.path);
        drop(self.file.take());
    }
}

/// Where the runtime folder's lock of mission `name` lives.
pub(crate) fn lock_path(root: &Path, name: &str) -> PathBuf {
    root.join(format!("{name}.lock"))
}

/// Where the shared memory's lock of the missions with `prefix` lives (none without a
/// `/dev/shm`: the mission's shared files are then in its runtime folder).
pub(crate) fn shm_lock_path(prefix: &str) -> Option<PathBuf> {
    let shm = Path::new("/dev/shm");
    shm.is_dir().then(|| shm.join(format!("{prefix}lock")))
}

/// The locks of mission `name` under `root`, in the order they are taken.
fn paths(root: &Path, name: &str) -> Vec<PathBuf> {
    let mut out = vec![lock_path(root, name)];
    out.extend(shm_lock_path(&crate::env::prefix_of(name)));
    out
}

/// Who holds a lock that could not be taken.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Holder {
    World(Option<u32>),
    Cleaner,
}

fn holder(path: &Path) -> Holder {
    let mut text = String::new();
    let _ = File::open(path).and_then(|mut f| f.read_to_string(&mut text));
    let text = text.trim();
    if text.starts_with(CLEANER) {
        Holder::Cleaner
    } else {
        Holder::World(text.parse().ok())
    }
}

/// The runtime folder must be a folder (it is made if it is missing).
pub(crate) fn ensure_root(root: &Path) -> Result<(), ShmError> {
    let bad = |why: String| ShmError::RuntimeDir {
        path: root.to_path_buf(),
        why,
    };
    match std::fs::metadata(root) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(bad("it is a file, not a folder".into())),
        Err(_) => std::fs::create_dir_all(root).map_err(|e| bad(e.to_string())),
    }
}

/// Something other than a regular file at a lock's path is not a lock, and not ours to remove.
fn check_is_lock(name: &str, path: &Path) -> Result<(), ShmError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(ShmError::NotALock {
            name: name.to_owned(),
            path: path.to_path_buf(),
        }),
        _ => Ok(()),
    }
}

/// Lock `path` (made if missing) and write `content` in it, or say who holds it.
fn try_lock(name: &str, path: &Path, content: &str) -> Result<Result<Held, Holder>, ShmError> {
    check_is_lock(name, path)?;
    // A lock file removed by its last owner between our open and our lock is not the lock any
    // more: try again with the file now at the path.
    for _ in 0..16 {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| ShmError::io(format!("opening {}", path.display()), e))?;
        let mut locked = match Flock::lock(file, FlockArg::LockExclusiveNonblock) {
            Ok(l) => l,
            Err((_, nix::errno::Errno::EWOULDBLOCK)) => return Ok(Err(holder(path))),
            Err((_, e)) => {
                return Err(ShmError::io(
                    format!("locking {}", path.display()),
                    std::io::Error::from(e),
                ));
            }
        };
        let same = match (locked.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
            _ => false,
        };
        if !same {
            continue;
        }
        let written = locked
            .set_len(0)
            .and_then(|_| locked.rewind())
            .and_then(|_| write!(locked, "{content}"))
            .and_then(|_| locked.flush());
        written.map_err(|e| ShmError::io(format!("writing {}", path.display()), e))?;
        return Ok(Ok(Held {
            path: path.to_path_buf(),
            file: Some(locked),
        }));
    }
    Ok(Err(Holder::World(None)))
}

impl MissionLock {
    /// Take the name `name` under `root` for a world, or say who has it. A cleaner that holds
    /// it is waited for.
    pub fn acquire(root: &Path, name: &str) -> Result<MissionLock, ShmError> {
        ensure_root(root)?;
        let pid = std::process::id().to_string();
        let end = Instant::now() + CLEANER_WAIT;
        let mut held = Vec::new();
        for path in paths(root, name) {
            loop {
                match try_lock(name, &path, &pid)? {
                    Ok(h) => {
                        held.push(h);
                        break;
                    }
                    Err(Holder::Cleaner) if Instant::now() < end => {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    Err(Holder::World(pid)) => return Err(running(name, pid)),
                    Err(Holder::Cleaner) => return Err(running(name, None)),
                }
            }
        }
        Ok(MissionLock { held })
    }

    /// Take the name `name` under `root` to remove what a dead mission of it left; none if a
    /// world (or another cleaner) holds it.
    pub(crate) fn for_cleaning(root: &Path, name: &str) -> Result<Option<MissionLock>, ShmError> {
        Self::cleaning(&paths(root, name), name)
    }

    /// As [`Self::for_cleaning`], for shared memory whose mission's name is not known here
    /// (a mission of another runtime folder): only its shared memory's lock.
    pub(crate) fn for_cleaning_prefix(prefix: &str) -> Result<Option<MissionLock>, ShmError> {
        let paths: Vec<PathBuf> = shm_lock_path(prefix).into_iter().collect();
        Self::cleaning(&paths, prefix)
    }

    fn cleaning(paths: &[PathBuf], name: &str) -> Result<Option<MissionLock>, ShmError> {
        let content = format!("{CLEANER} {}", std::process::id());
        let mut held = Vec::new();
        for path in paths {
            match try_lock(name, path, &content)? {
                Ok(h) => held.push(h),
                Err(_) => return Ok(None),
            }
        }
        Ok(Some(MissionLock { held }))
    }

    /// Whether the name is free now (nothing is taken: for a launcher's early check). A
    /// runtime folder that is a file, or a lock path that is not a file, is an error.
    pub fn check_free(root: &Path, name: &str) -> Result<(), ShmError> {
        if std::fs::metadata(root).is_ok_and(|m| !m.is_dir()) {
            return Err(ShmError::RuntimeDir {
                path: root.to_path_buf(),
                why: "it is a file, not a folder".into(),
            });
        }
        let end = Instant::now() + CLEANER_WAIT;
        for path in paths(root, name) {
            check_is_lock(name, &path)?;
            loop {
                let Ok(file) = OpenOptions::new().read(true).write(true).open(&path) else {
                    break;
                };
                match Flock::lock(file, FlockArg::LockExclusiveNonblock) {
                    Err((_, nix::errno::Errno::EWOULDBLOCK)) => match holder(&path) {
                        Holder::Cleaner if Instant::now() < end => {
                            std::thread::sleep(Duration::from_millis(5));
                        }
                        Holder::World(pid) => return Err(running(name, pid)),
                        Holder::Cleaner => return Err(running(name, None)),
                    },
                    _ => break,
                }
            }
        }
        Ok(())
    }
}

fn running(name: &str, pid: Option<u32>) -> ShmError {
    ShmError::MissionRunning {
        name: name.to_owned(),
        pid,
    }
}

impl Drop for MissionLock {
    fn drop(&mut self) {
        // The shared memory's lock first: the reverse of the order they are taken in.
        while let Some(h) = self.held.pop() {
            drop(h);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tempfile_dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    fn name(test: &str) -> String {
        format!("lock-{test}-{}", std::process::id())
    }

    #[test]
    fn a_name_has_one_owner_and_is_free_again_after() {
        let root = tempfile_dir();
        let root = root.path();
        let m = name("owner");
        let a = MissionLock::acquire(root, &m).unwrap();
        let e = MissionLock::acquire(root, &m).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains(&format!("pid {}", std::process::id())),
            "{text}"
        );
        assert!(MissionLock::check_free(root, &m).is_err());
        assert!(MissionLock::check_free(root, &name("other")).is_ok());
        assert!(MissionLock::for_cleaning(root, &m).unwrap().is_none());
        drop(a);
        assert!(!lock_path(root, &m).exists());
        for p in paths(root, &m) {
            assert!(!p.exists(), "{}", p.display());
        }
        MissionLock::check_free(root, &m).unwrap();
        let b = MissionLock::acquire(root, &m).unwrap();
        drop(b);
    }

    #[test]
    fn a_name_running_in_another_runtime_folder_is_taken_too() {
        let (r1, r2) = (tempfile_dir(), tempfile_dir());
        let m = name("roots");
        let a = MissionLock::acquire(r1.path(), &m).unwrap();
        if shm_lock_path(&crate::env::prefix_of(&m)).is_some() {
            // The two would share their shared memory's names.
            let e = MissionLock::acquire(r2.path(), &m).unwrap_err();
            assert!(matches!(e, ShmError::MissionRunning { .. }), "{e}");
            assert!(MissionLock::check_free(r2.path(), &m).is_err());
        }
        drop(a);
        drop(MissionLock::acquire(r2.path(), &m).unwrap());
    }

    #[test]
    fn a_world_waits_for_a_cleaner_and_a_cleaner_never_waits() {
        let root = tempfile_dir();
        let root = root.path().to_path_buf();
        let m = name("cleaner");
        let cleaner = MissionLock::for_cleaning(&root, &m).unwrap().unwrap();
        assert!(MissionLock::for_cleaning(&root, &m).unwrap().is_none());
        let (r, n) = (root.clone(), m.clone());
        let world = std::thread::spawn(move || MissionLock::acquire(&r, &n).map(drop));
        std::thread::sleep(Duration::from_millis(50));
        drop(cleaner);
        world
            .join()
            .unwrap()
            .expect("the world took the name after the cleaner");
    }

    #[test]
    fn what_is_not_a_lock_file_is_an_error_and_left_alone() {
        let root = tempfile_dir();
        let m = name("dir");
        let path = lock_path(root.path(), &m);
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("keep"), "mine").unwrap();
        let e = MissionLock::check_free(root.path(), &m).unwrap_err();
        assert!(matches!(e, ShmError::NotALock { .. }), "{e}");
        assert!(e.to_string().contains("is not a lock file"), "{e}");
        let e = MissionLock::acquire(root.path(), &m).unwrap_err();
        assert!(matches!(e, ShmError::NotALock { .. }), "{e}");
        assert!(MissionLock::for_cleaning(root.path(), &m).is_err());
        assert!(path.join("keep").exists());
        let file = root.path().join("a-file");
        std::fs::write(&file, "").unwrap();
        let e = MissionLock::check_free(&file, &m).unwrap_err();
        assert!(matches!(e, ShmError::RuntimeDir { .. }), "{e}");
        let e = MissionLock::acquire(&file, &m).unwrap_err();
        assert!(e.to_string().contains("is a file, not a folder"), "{e}");
    }
}
