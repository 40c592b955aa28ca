//! One mission's place on the machine: its name and wire id, its runtime directory (mission
//! file, iceoryx2's node and service files), its iceoryx2 prefix in /dev/shm, and the cleanup
//! that removes all of it. Two missions never share a service, a file or a prefix.

use crate::error::ShmError;
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The longest path of a Unix socket (`sun_path` less its terminating NUL).
const MAX_SOCKET_PATH: usize = 107;

/// What the world writes for its agents: enough to rebuild the same parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionFile {
    pub name: String,
    pub config_text: String,
    pub base_dir: PathBuf,
    pub overrides: Vec<String>,
    pub world_pid: u32,
    /// The world process's start time (`liveness::ProcId`), so that agents know it for sure.
    #[serde(default)]
    pub world_start: u64,
    /// `--timings`: agents measure too, and leave their book in the mission's directory.
    #[serde(default)]
    pub timings: bool,
}

impl MissionFile {
    /// The world process that wrote this file, as the kernel knows it.
    pub fn world(&self) -> crate::liveness::ProcId {
        crate::liveness::ProcId {
            pid: self.world_pid,
            start: self.world_start,
        }
    }
}

impl MissionFile {
    /// The mission (parameters and runtime settings) this file describes.
    pub fn mission(&self) -> Result<hgmp_config::Mission, ShmError> {
        Ok(hgmp_config::parse_mission(
            &self.config_text,
            &self.base_dir,
            &self.overrides,
        )?)
    }
}

/// A mission's name, id, directory, prefix and iceoryx2 config.
#[derive(Clone, Debug)]
pub struct MissionEnv {
    pub name: String,
    /// The wire id of the name (`hgmp_proto::mission_id`).
    pub id: u64,
    pub dir: PathBuf,
    pub prefix: String,
    /// iceoryx2's root path: its node and service files and event sockets.
    pub iox_root: PathBuf,
    pub config: Config,
}

/// Where iceoryx2 keeps a mission's node and service files and event sockets: in `/dev/shm`
/// (`PREFIX` + `iox/`) where there is one, so that the hundreds of small files a mission makes
/// (and the fsyncs iceoryx2 asks for) are in memory, not on a disk (a world's start-up took
/// ~150 ms on ext4, most of it creating and syncing these); else in the mission's directory.
fn iox_root(dir: &Path, prefix: &str) -> PathBuf {
    let shm = Path::new("/dev/shm");
    if shm.is_dir() {
        shm.join(format!("{prefix}iox"))
    } else {
        dir.join("iox")
    }
}

/// The prefix of mission `name`'s shared memory: `hgmp_` and 12 hex digits of its id, `_`.
pub(crate) fn prefix_of(name: &str) -> String {
    let id = hgmp_proto::mission_id(name);
    format!("hgmp_{:012x}_", id & 0xffff_ffff_ffff)
}

/// The iceoryx2 config of the mission whose shared memory has `prefix` and whose node and
/// service files are under `iox_root`.
pub(crate) fn iox_config(prefix: &str, iox_root: &Path) -> Result<Config, ShmError> {
    let mut config = Config::default();
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| ShmError::iox("prefix", e))?;
    let root = format!("{}/", iox_root.display());
    config.global.set_root_path(
        &iceoryx2::prelude::Path::new(root.as_bytes())
            .map_err(|e| ShmError::iox("root path", e))?,
    );
    // iceoryx2 scans for dead nodes whenever a node is made or dropped and a service opened,
    // reading every node's details file (a TOML copy of the whole config): with 500 agents
    // each opening a dozen services, half a million parses, most of a minute of start-up.
    // The world does it instead: when it sees a death (`IpcWorld::dead_nodes`) and at the
    // end; a port that finds its service full of a dead node's ports cleans that service and
    // tries again (`stale::port`).
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config.global.service.cleanup_dead_nodes_on_open = false;
    // A client talks to one server (a gatherer's): room for 4 connections of servers gone,
    // not iceoryx2's 128, which a hunter's first link to each gatherer zeroed (~0.5 MB of
    // page faults a link, 9% of the CPU of the first ticks with 500 agents).
    config
        .defaults
        .request_response
        .client_expired_connection_buffer = 4;
    Ok(config)
}

impl MissionEnv {
    pub fn new(name: &str) -> Result<Self, ShmError> {
        Self::in_root(name, &runtime_root())
    }

    /// The mission `name` whose runtime directories are under `root` (what `$HGMP_RUNTIME_DIR`
    /// says for [`MissionEnv::new`]): for a test or tool that joins another process's mission.
    pub fn in_root(name: &str, root: &Path) -> Result<Self, ShmError> {
        // The first character must not be `-`: the name goes on the child processes' command
        // lines (`--mission NAME`), where `-x` would read as an option.
        let ok = name.len() <= 64
            && name
                .bytes()
                .next()
                .is_some_and(|b| b.is_ascii_alphanumeric())
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !ok {
            return Err(ShmError::MissionName(name.into()));
        }
        let dir = root.join(name);
        let id = hgmp_proto::mission_id(name);
        let prefix = prefix_of(name);
        let iox_root = iox_root(&dir, &prefix);
        // iceoryx2's event sockets live in its root as `PREFIX<up to 39 digits>.event`, and a
        // Unix socket path has at most 107 bytes: say so here rather than fail deep inside.
        let longest = iox_root.as_os_str().len() + 1 + 18 + 39 + ".event".len();
        if longest > MAX_SOCKET_PATH {
            return Err(ShmError::PathTooLong {
                dir: dir.clone(),
                over: longest - MAX_SOCKET_PATH,
            });
        }
        let config = iox_config(&prefix, &iox_root)?;
        Ok(MissionEnv {
            name: name.into(),
            id,
            dir,
            prefix,
            iox_root,
            config,
        })
    }

    /// `hgmp/<mission>/<what>`.
    pub fn service(&self, what: &str) -> Result<ServiceName, ShmError> {
        let name = format!("hgmp/{}/{}", self.name, what);
        ServiceName::new(&name).map_err(|e| ShmError::iox(format!("service name {name}"), e))
    }

    pub(crate) fn mission_file(&self) -> PathBuf {
        self.dir.join("mission.json")
    }

    /// Create the directory and write the mission file (the world does this first).
    pub fn write_mission(&self, m: &MissionFile) -> Result<(), ShmError> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| ShmError::io(format!("creating {}", self.dir.display()), e))?;
        // The mission's iceoryx2 config, for iceoryx2's own tools (`iox2`, see the README);
        let iox = format!(
            "[global]\nroot-path = \"{}/\"\nprefix = \"{}\"\n",
            self.iox_root.display(),
            self.prefix
        );
        // iceoryx2's tools read `config/iceoryx2.toml` of the directory they run in.
        let iox_dir = self.dir.join("config");
        std::fs::create_dir_all(&iox_dir)
            .map_err(|e| ShmError::io(format!("creating {}", iox_dir.display()), e))?;
        let iox_path = iox_dir.join("iceoryx2.toml");
        std::fs::write(&iox_path, iox)
            .map_err(|e| ShmError::io(format!("writing {}", iox_path.display()), e))?;
        let tmp = self.dir.join("mission.json.tmp");
        let text = serde_json::to_string_pretty(m).expect("a mission file serialises");
        std::fs::write(&tmp, text)
            .map_err(|e| ShmError::io(format!("writing {}", tmp.display()), e))?;
        std::fs::rename(&tmp, self.mission_file())
            .map_err(|e| ShmError::io(format!("writing {}", self.mission_file().display()), e))
    }

    /// Read the mission file, waiting up to `timeout` for the world to write it. The file of a
    /// world that is dead (a crashed earlier run of the name) is not the mission: wait for the
    /// next world to write its own.
    pub fn read_mission(&self, timeout: Duration) -> Result<MissionFile, ShmError> {
        let start = Instant::now();
        loop {
            if let Ok(text) = std::fs::read_to_string(self.mission_file()) {
                let file: MissionFile =
                    serde_json::from_str(&text).map_err(|why| ShmError::BadMissionFile {
                        path: self.mission_file(),
                        why,
                    })?;
                if file.world().alive() {
                    return Ok(file);
                }
            }
            if start.elapsed() >= timeout {
                return Err(ShmError::NoMission(self.name.clone()));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Files of this mission still on the machine: shared memory with its prefix (a lock of
    /// it left behind too), its runtime directory, and its name's lock file.
    pub fn leftovers(&self) -> Vec<PathBuf> {
        let mut out = shm_entries(&self.prefix);
        if self.dir.exists() {
            out.push(self.dir.clone());
        }
        if let Some(root) = self.dir.parent() {
            let lock = crate::lock::lock_path(root, &self.name);
            // A folder there is in the way of the lock, but it is not the mission's.
            if lock.is_file() {
                out.push(lock);
            }
        }
        out
    }

    /// For a launcher, after its world's process ended: remove what is left of the mission
    /// under its name's locks, unless a world holds the name now (what is there is that
    /// world's). `ours`: the launcher's world had the name (it said it was ready) and every
    /// process the launcher started is gone; otherwise nothing is removed while a process of
    /// the mission is alive. What of the mission is left after (nothing, normally; nothing
    /// either when it was not this launcher's to remove).
    pub fn clean_after_world(&self, ours: bool) -> Vec<PathBuf> {
        let Some(root) = self.dir.parent() else {
            return Vec::new();
        };
        let Ok(Some(lock)) = crate::lock::MissionLock::for_cleaning(root, &self.name) else {
            return Vec::new();
        };
        if !ours && crate::nodes::census(&self.config).alive > 0 {
            return Vec::new();
        }
        self.remove_all();
        drop(lock);
        self.leftovers()
    }

    /// Remove everything of this mission: stale resources of dead nodes, shared memory with the
    /// prefix (iceoryx2 leaves a counter file, and a process killed while starting can leave
    /// files no iceoryx2 call removes), and the runtime directory; never a lock of its name.
    /// Call it when no process of the mission is alive any more, holding the name.
    pub fn cleanup(&self) {
        self.remove_all();
    }

    /// [`Self::cleanup`], and what it removed.
    pub(crate) fn remove_all(&self) -> Vec<PathBuf> {
        let before = shm_entries(&self.prefix);
        if self.dir.exists() || self.iox_root.exists() {
            crate::nodes::remove_dead(&self.config);
        }
        remove_shm(&self.prefix);
        let mut removed = gone(before);
        if self.dir.exists() && std::fs::remove_dir_all(&self.dir).is_ok() {
            removed.push(self.dir.clone());
        }
        removed
    }
}

/// The entries of `/dev/shm` with `prefix`, sorted.
pub(crate) fn shm_entries(prefix: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = match std::fs::read_dir("/dev/shm") {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
            .map(|e| e.path())
            .collect(),
        Err(_) => Vec::new(),
    };
    out.sort();
    out
}

/// Remove the entries of `/dev/shm` with `prefix`, but its lock.
pub(crate) fn remove_shm(prefix: &str) {
    let lock = crate::lock::shm_lock_path(prefix);
    for p in shm_entries(prefix) {
        if Some(&p) == lock.as_ref() {
            continue;
        }
        let is_dir = std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir());
        let _ = if is_dir {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
    }
}

/// Of `paths`, those that are gone now.
pub(crate) fn gone(paths: Vec<PathBuf>) -> Vec<PathBuf> {
    paths
        .into_iter()
        .filter(|p| std::fs::symlink_metadata(p).is_err())
        .collect()
}

/// Where missions keep their files: `$HGMP_RUNTIME_DIR`, or `hgmp` in the temp directory.
pub fn runtime_root() -> PathBuf {
    std::env::var_os("HGMP_RUNTIME_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("hgmp"))
}

/// A fresh mission name for this process: `m<pid>-<counter>-<time>`.
pub fn unique_name() -> String {
    use std::sync::atomic::{AtomicU32, Ordering};
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64);
    format!("m{}-{}-{:x}", std::process::id(), n, t & 0xff_ffff_ffff)
}

/// The directory of the config file, for resolving a relative map path.
pub fn base_dir_of(config: Option<&Path>) -> PathBuf {
    let dir = config
        .and_then(|p| p.parent())
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lock::{MissionLock, lock_path};

    #[test]
    fn a_launcher_removes_a_mission_only_when_no_one_else_has_it() {
        let root = tempfile::tempdir().unwrap();
        let env = MissionEnv::in_root(&unique_name(), root.path()).unwrap();
        let fill = || {
            std::fs::create_dir_all(&env.dir).unwrap();
            std::fs::write(env.mission_file(), "{}").unwrap();
        };
        fill();
        // Another launch's world has the name: its files.
        let held = MissionLock::acquire(root.path(), &env.name).unwrap();
        assert!(env.clean_after_world(true).is_empty());
        assert!(env.mission_file().exists());
        drop(held);
        // Not this launch's world, and a process of the mission lives: not yet.
        let n = crate::nodes::node(&env, "hunter-0").unwrap();
        assert!(env.clean_after_world(false).is_empty());
        assert!(env.mission_file().exists());
        drop(n);
        assert!(env.clean_after_world(false).is_empty());
        assert!(!env.dir.exists());
        // Its own world's: removed, whatever lives.
        fill();
        let n = crate::nodes::node(&env, "hunter-0").unwrap();
        assert!(env.clean_after_world(true).is_empty());
        assert!(!env.dir.exists());
        drop(n);
        env.cleanup();
        // A folder where the name's lock goes is not the mission's: never removed, nor listed.
        fill();
        let odd = lock_path(root.path(), &env.name);
        std::fs::create_dir(&odd).unwrap();
        assert!(env.clean_after_world(true).is_empty());
        assert!(odd.is_dir() && env.mission_file().exists());
        assert_eq!(env.leftovers(), std::slice::from_ref(&env.dir));
        env.cleanup();
        assert!(odd.is_dir(), "cleanup never removes a lock's path");
    }
}
