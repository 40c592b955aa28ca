//! Shared-memory files that a process killed while making them left empty. iceoryx2 makes a
//! file write-only and of size 0, then sizes it and makes it readable; opening one that never
//! got that far (its maker died in between), iceoryx2 waits for it without end (the
//! `MappingSizeIsZero` case of its `posix_shared_memory` open has no timeout). Its dead-node
//! cleanup opens the files of a dead process's ports, so one such file hung the world's
//! cleanup for good. Every call into that cleanup runs under [`watch`]: while it runs, a thread
//! unlinks the mission's stillborn files (empty, not readable, older than [`STILLBORN`]), and
//! the open then fails as for a file that is gone, which the cleanup skips.

use iceoryx2::config::Config;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, SystemTime};

/// How old an empty, unreadable file must be to count as stillborn: iceoryx2 sizes a file
/// microseconds after making it, so a live maker is never near this.
pub const STILLBORN: Duration = Duration::from_millis(500);

/// How often the watching thread looks.
const LOOK: Duration = Duration::from_millis(50);

/// The files of `/dev/shm` under `prefix` that are stillborn at `now`: regular, empty, without
/// the owner's read permission, changed at least `age` ago.
pub fn stillborn(dir: &Path, prefix: &str, age: Duration, now: SystemTime) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .filter(|e| {
            e.metadata().is_ok_and(|m| {
                let changed = SystemTime::UNIX_EPOCH
                    + Duration::new(
                        m.ctime().max(0) as u64,
                        m.ctime_nsec().clamp(0, 999_999_999) as u32,
                    );
                m.is_file()
                    && m.len() == 0
                    && m.permissions().mode() & 0o400 == 0
                    && now.duration_since(changed).is_ok_and(|d| d >= age)
            })
        })
        .map(|e| e.path())
        .collect();
    out.sort();
    out
}

/// Run `f` (a call into iceoryx2's dead-node cleanup for the mission of `config`) while a
/// thread unlinks the mission's stillborn files; the thread ends with `f`.
pub fn watch<R>(config: &Config, f: impl FnOnce() -> R) -> R {
    let prefix = config.global.prefix.to_string();
    let done = Arc::new(AtomicBool::new(false));
    let seen = done.clone();
    let watcher = std::thread::Builder::new()
        .name("stillborn".into())
        .spawn(move || {
            while !seen.load(Ordering::Acquire) {
                for p in stillborn(Path::new("/dev/shm"), &prefix, STILLBORN, SystemTime::now()) {
                    tracing::warn!(
                        "removing {}: left empty by a process killed while making it",
                        p.display()
                    );
                    let _ = std::fs::remove_file(&p);
                }
                std::thread::park_timeout(LOOK);
            }
        });
    let out = f();
    done.store(true, Ordering::Release);
    if let Ok(w) = watcher {
        w.thread().unpark();
        let _ = w.join();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs::Permissions;

    fn file(dir: &Path, name: &str, bytes: &[u8], mode: u32) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        std::fs::set_permissions(&p, Permissions::from_mode(mode)).unwrap();
        p
    }

    #[test]
    fn only_old_empty_unreadable_files_of_the_prefix_are_stillborn() {
        let d = tempfile::tempdir().unwrap();
        let dead = file(d.path(), "hgmp_x_a.connection", b"", 0o200);
        file(d.path(), "hgmp_x_b.connection", b"", 0o600); // readable: made
        file(d.path(), "hgmp_x_c.connection", b"data", 0o200); // sized: being made
        file(d.path(), "hgmp_y_d.connection", b"", 0o200); // another mission's
        let now = SystemTime::now();
        assert_eq!(
            stillborn(d.path(), "hgmp_x_", STILLBORN, now),
            Vec::<PathBuf>::new()
        );
        let later = now + STILLBORN + Duration::from_millis(1);
        assert_eq!(stillborn(d.path(), "hgmp_x_", STILLBORN, later), vec![dead]);
    }

    #[test]
    fn the_watch_unlinks_a_stillborn_file_of_the_mission_while_its_call_runs() {
        let env = crate::test_env::env();
        let shm = Path::new("/dev/shm");
        let dead = file(
            shm,
            &format!("{}stillborn.connection", env.prefix),
            b"",
            0o200,
        );
        let made = file(shm, &format!("{}made.connection", env.prefix), b"x", 0o600);
        // The call waits for the file to go, as iceoryx2's open would, but bounded.
        let gone = watch(&env.config, || {
            (0..200).any(|_| {
                std::thread::sleep(Duration::from_millis(25));
                !dead.exists()
            })
        });
        assert!(gone, "the stillborn file is still there after 5 s");
        assert!(made.exists(), "a made file is left alone");
        let _ = std::fs::remove_file(&made);
    }
}
