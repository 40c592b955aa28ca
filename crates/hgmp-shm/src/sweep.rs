//! What dead missions of any name left on this machine, found and removed: a world killed with
//! its launcher leaves its runtime folder, its name's lock and its shared memory. A mission is
//! dead when no world holds its name and none of its processes is alive (iceoryx2's nodes say);
//! its dead nodes' resources are removed by iceoryx2's dead-node cleanup, the rest by name,
//! under the name's locks. Every world sweeps as it starts (`hgmp_ipc::world::serve`), and
//! `hgmp clean` does it by hand; a live mission's files are never touched. The shared memory of
//! a mission of another runtime folder is left to that folder's own cleaners for a minute
//! ([`QUIET`]): two cleaners of one mission at once race over its files.

use crate::env::{MissionEnv, gone, iox_config, remove_shm, shm_entries};
use crate::lock::{MissionLock, lock_path, shm_lock_path};
use crate::nodes::{Census, census, remove_dead};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// How long shared memory that no world's lock covers must have been left unchanged before it
/// counts as dead: a world of an older version takes no lock there, and one that starts is
/// making its files this very moment.
const QUIET: Duration = Duration::from_secs(60);

/// What a sweep did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Sweep {
    /// The dead missions removed, with what of each was removed.
    pub removed: Vec<Swept>,
    /// The missions left alone, and why.
    pub kept: Vec<Kept>,
}

/// A dead mission removed: its name (or, for a mission of another runtime folder, its shared
/// memory's prefix), and the paths removed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Swept {
    pub mission: String,
    pub paths: Vec<PathBuf>,
}

/// A mission left alone, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Kept {
    pub mission: String,
    pub why: String,
}

/// What a sweep sees of one mission whose name no world holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Seen {
    /// A lock of the name (in the runtime folder, or beside the shared memory) was there: a
    /// world of this version had the name, and holds it no more.
    pub locked_before: bool,
    pub nodes: Census,
    /// Since the mission's newest file last changed.
    pub quiet_for: Duration,
}

/// Whether what a sweep saw is a dead mission; if not, why it is left alone.
pub(crate) fn verdict(seen: &Seen) -> Result<(), String> {
    if seen.nodes.alive > 0 {
        let n = seen.nodes.alive;
        return Err(format!(
            "{n} of its processes {} alive",
            if n == 1 { "is" } else { "are" }
        ));
    }
    let recent = seen.quiet_for < QUIET;
    let secs = seen.quiet_for.as_secs();
    if recent && !seen.locked_before {
        return Err(format!(
            "no world's lock covers it and it changed {secs} s ago: it may be starting"
        ));
    }
    if recent && seen.nodes.undefined > 0 {
        return Err(format!(
            "a process was making its node {secs} s ago: it may be starting"
        ));
    }
    Ok(())
}

/// Find the dead missions under the runtime folder `root` and in `/dev/shm` (of any runtime
/// folder), and remove what they left.
pub fn sweep(root: &Path) -> Sweep {
    let mut out = Sweep::default();
    let mut done = Vec::new();
    for name in names_in(root) {
        let Ok(env) = MissionEnv::in_root(&name, root) else {
            continue;
        };
        done.push(env.prefix.clone());
        match sweep_named(&env, root) {
            Ok(Some(paths)) => out.removed.push(Swept {
                mission: name,
                paths,
            }),
            Ok(None) => {}
            Err(why) => out.kept.push(Kept { mission: name, why }),
        }
    }
    for prefix in prefixes() {
        if done.contains(&prefix) {
            continue;
        }
        match sweep_prefix(&prefix) {
            Ok(Some(paths)) => out.removed.push(Swept {
                mission: prefix,
                paths,
            }),
            Ok(None) => {}
            Err(why) => out.kept.push(Kept {
                mission: prefix,
                why,
            }),
        }
    }
    out
}

/// The mission names that have a lock file or a folder under `root`, sorted.
fn names_in(root: &Path) -> Vec<String> {
    let Ok(rd) = std::fs::read_dir(root) else {
        return Vec::new();
    };
    let mut names: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let file = e.file_name().to_string_lossy().into_owned();
            let kind = e.file_type().ok()?;
            match file.strip_suffix(".lock") {
                Some(name) if kind.is_file() => Some(name.to_owned()),
                None if kind.is_dir() => Some(file),
                _ => None,
            }
        })
        .collect();
    names.sort();
    names.dedup();
    names
}

/// The prefixes of the missions with shared memory in `/dev/shm`, sorted.
fn prefixes() -> Vec<String> {
    let Ok(rd) = std::fs::read_dir("/dev/shm") else {
        return Vec::new();
    };
    let mut out: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| prefix_of_entry(&e.file_name().to_string_lossy()))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// The prefix a `/dev/shm` entry's name begins with, if it is a mission's: `hgmp_`, 12 hex
/// digits, `_`.
fn prefix_of_entry(file: &str) -> Option<String> {
    let rest = file.strip_prefix("hgmp_")?;
    let hex = rest.get(..12)?;
    let ok = hex
        .bytes()
        .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
        && rest.as_bytes().get(12) == Some(&b'_');
    ok.then(|| format!("hgmp_{hex}_"))
}

/// Whether `dir` is a mission's runtime folder: one a world wrote, or an empty one.
fn is_mission_dir(dir: &Path) -> bool {
    dir.join("mission.json").is_file()
        || dir.join("config/iceoryx2.toml").is_file()
        || std::fs::read_dir(dir).is_ok_and(|mut rd| rd.next().is_none())
}

/// Sweep the mission `env` of the runtime folder `root`: what was removed (none: nothing was
/// there), or why it is left alone.
fn sweep_named(env: &MissionEnv, root: &Path) -> Result<Option<Vec<PathBuf>>, String> {
    let locks: Vec<PathBuf> = std::iter::once(lock_path(root, &env.name))
        .chain(shm_lock_path(&env.prefix))
        .filter(|p| p.is_file())
        .collect();
    if env.dir.exists() && !is_mission_dir(&env.dir) {
        return Err(format!("{} is not a mission's folder", env.dir.display()));
    }
    let lock = match MissionLock::for_cleaning(root, &env.name) {
        Ok(Some(lock)) => lock,
        Ok(None) => return Err(held_by(&lock_path(root, &env.name))),
        Err(e) => return Err(e.to_string()),
    };
    // The name's lock protocol holds in this runtime folder: a world here would hold it.
    let seen = Seen {
        locked_before: true,
        nodes: census(&env.config),
        quiet_for: quiet_for(&env.prefix),
    };
    verdict(&seen)?;
    let mut removed = env.remove_all();
    drop(lock);
    removed.extend(locks.into_iter().filter(|p| !p.exists()));
    Ok((!removed.is_empty()).then_some(removed))
}

/// Sweep the shared memory with `prefix` of a mission of another runtime folder, once it has
/// been left alone for [`QUIET`]: until then its own folder's next world or `hgmp clean`
/// removes it (with its runtime folder, which this sweep cannot see), and a second cleaner
/// working at once would race with that one.
fn sweep_prefix(prefix: &str) -> Result<Option<Vec<PathBuf>>, String> {
    let quiet = quiet_for(prefix);
    if quiet < QUIET {
        return Err(format!(
            "a mission of another runtime folder, changed {} s ago: left to that folder's \
             cleaners for {} s",
            quiet.as_secs(),
            QUIET.as_secs()
        ));
    }
    let shm_lock = shm_lock_path(prefix);
    let locked_before = shm_lock.as_ref().is_some_and(|p| p.is_file());
    let lock = match MissionLock::for_cleaning_prefix(prefix) {
        Ok(Some(lock)) => lock,
        Ok(None) => return Err(held_by(shm_lock.as_deref().unwrap_or(Path::new("")))),
        Err(e) => return Err(e.to_string()),
    };
    let iox_root = Path::new("/dev/shm").join(format!("{prefix}iox"));
    let config = iox_config(prefix, &iox_root).map_err(|e| e.to_string())?;
    let seen = Seen {
        locked_before,
        nodes: census(&config),
        quiet_for: quiet,
    };
    verdict(&seen)?;
    let before: Vec<PathBuf> = shm_entries(prefix)
        .into_iter()
        .filter(|p| Some(p) != shm_lock.as_ref() || locked_before)
        .collect();
    remove_dead(&config);
    remove_shm(prefix);
    drop(lock);
    let removed = gone(before);
    Ok((!removed.is_empty()).then_some(removed))
}

/// Who holds the lock at `path`, in words.
fn held_by(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    match text.trim().parse::<u32>() {
        Ok(pid) => format!("its world (pid {pid}) is running"),
        Err(_) => "a world or another cleaner holds its name".into(),
    }
}

/// How long ago the newest of the mission's shared files changed (its folders' entries too;
/// not its lock, which a cleaner makes).
fn quiet_for(prefix: &str) -> Duration {
    let iox = Path::new("/dev/shm").join(format!("{prefix}iox"));
    let lock = shm_lock_path(prefix);
    let newest = shm_entries(prefix)
        .into_iter()
        .filter(|p| Some(p) != lock.as_ref())
        .chain([iox.join("nodes"), iox.join("services")])
        .filter_map(|p| std::fs::symlink_metadata(p).ok()?.modified().ok())
        .max();
    newest
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .unwrap_or(Duration::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(locked_before: bool, alive: usize, undefined: usize, secs: u64) -> Seen {
        Seen {
            locked_before,
            nodes: Census {
                alive,
                dead: 3,
                undefined,
            },
            quiet_for: Duration::from_secs(secs),
        }
    }

    #[test]
    fn a_mission_is_dead_when_nobody_holds_it_and_none_of_its_processes_lives() {
        // The world's lock was there and is free: dead at once, even just now.
        assert_eq!(verdict(&seen(true, 0, 0, 0)), Ok(()));
        // An agent still alive: not yet.
        let e = verdict(&seen(true, 1, 0, 600)).unwrap_err();
        assert!(e.contains("1 of its processes is alive"), "{e}");
        // No lock ever: a world of another version, or one starting; only once quiet.
        assert!(verdict(&seen(false, 0, 0, 5)).is_err());
        assert_eq!(verdict(&seen(false, 0, 0, 61)), Ok(()));
        // A node half made: someone may be making it now, unless it is old.
        assert!(verdict(&seen(true, 0, 1, 1)).is_err());
        assert_eq!(verdict(&seen(true, 0, 1, 61)), Ok(()));
    }

    #[test]
    fn only_a_missions_shared_memory_has_a_prefix() {
        assert_eq!(
            prefix_of_entry("hgmp_0123456789ab_iox").as_deref(),
            Some("hgmp_0123456789ab_")
        );
        assert_eq!(
            prefix_of_entry("hgmp_0123456789ab_lock").as_deref(),
            Some("hgmp_0123456789ab_")
        );
        for other in [
            "hgmp_0123456789a_x",
            "hgmp_0123456789AB_x",
            "iox2_x",
            "hgmp_",
        ] {
            assert_eq!(prefix_of_entry(other), None, "{other}");
        }
    }

    /// The shared memory of a dead mission of another runtime folder: left to that folder's
    /// cleaners while it is fresh, removed by any sweep once it has been left for a minute.
    #[test]
    fn another_folders_dead_shared_memory_waits_a_minute_for_its_own_cleaners() {
        let (ours, theirs) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let dead = MissionEnv::in_root(&crate::env::unique_name(), theirs.path()).unwrap();
        let file = Path::new("/dev/shm").join(format!("{}counter", dead.prefix));
        std::fs::write(&file, "").unwrap();
        let s = sweep(ours.path());
        let kept = s.kept.iter().find(|k| k.mission == dead.prefix);
        assert!(
            kept.is_some_and(|k| k.why.contains("another runtime folder")),
            "{s:?}"
        );
        assert!(file.exists(), "fresh: not removed from another folder");
        let old = SystemTime::now() - QUIET - Duration::from_secs(5);
        std::fs::File::options()
            .write(true)
            .open(&file)
            .and_then(|f| f.set_modified(old))
            .unwrap();
        let s = sweep(ours.path());
        assert!(s.removed.iter().any(|w| w.mission == dead.prefix), "{s:?}");
        assert!(!file.exists());
    }

    #[test]
    fn a_dead_mission_is_removed_and_a_live_one_kept() {
        let root = tempfile::tempdir().unwrap();
        let (dead, live, odd) = (
            MissionEnv::in_root(&crate::env::unique_name(), root.path()).unwrap(),
            MissionEnv::in_root(&crate::env::unique_name(), root.path()).unwrap(),
            MissionEnv::in_root(&crate::env::unique_name(), root.path()).unwrap(),
        );
        // A dead world's leftovers: its folder, its stale lock, a file of its shared memory.
        std::fs::create_dir_all(dead.dir.join("config")).unwrap();
        std::fs::write(dead.dir.join("config/iceoryx2.toml"), "").unwrap();
        std::fs::write(lock_path(root.path(), &dead.name), "1").unwrap();
        let shm = Path::new("/dev/shm").is_dir();
        let counter = Path::new("/dev/shm").join(format!("{}counter", dead.prefix));
        if shm {
            std::fs::write(&counter, "").unwrap();
        }
        // A live world: its name held, a node of it alive.
        let held = MissionLock::acquire(root.path(), &live.name).unwrap();
        std::fs::create_dir_all(&live.dir).unwrap();
        std::fs::write(live.dir.join("mission.json"), "{}").unwrap();
        let node = crate::nodes::node(&live, "world").unwrap();
        // Someone's folder that happens to have a mission's name.
        std::fs::create_dir_all(&odd.dir).unwrap();
        std::fs::write(odd.dir.join("notes.txt"), "mine").unwrap();

        let s = sweep(root.path());
        let mine: Vec<&Swept> = s
            .removed
            .iter()
            .filter(|w| w.mission == dead.name)
            .collect();
        assert_eq!(mine.len(), 1, "{s:?}");
        assert!(mine[0].paths.contains(&dead.dir), "{s:?}");
        assert!(!dead.dir.exists() && !lock_path(root.path(), &dead.name).exists());
        assert!(!counter.exists());
        let kept = |m: &MissionEnv| s.kept.iter().find(|k| k.mission == m.name).cloned();
        assert!(kept(&live).unwrap().why.contains("is running"), "{s:?}");
        assert!(live.dir.join("mission.json").exists());
        assert!(kept(&odd).unwrap().why.contains("not a mission's folder"));
        assert!(odd.dir.join("notes.txt").exists());
        drop(node);
        drop(held);
        live.cleanup();
        let _ = std::fs::remove_dir_all(&odd.dir);
    }
}
