//! Before a multi-process mission starts, the launcher checks that this machine can hold it:
//! open files in the world and in each agent, memory maps, shared memory in /dev/shm (bytes
//! and files), memory, processes. The needs grow with the team (every agent has an event
//! service that every other may notify, so shared-memory files grow with its square). A
//! mission that cannot fit is refused with what it needs, what the machine allows and what to
//! raise, instead of failing midway. The soft open-file limit is raised to the hard one when
//! that is enough (children inherit it).
//!
//! Memory comes from the model's estimate (`hgmp_model::memory`); the other per-agent figures
//! are measured (BENCHMARKS.md, 150 agents on this machine: the world
//! held 1,641 descriptors and 1,158 maps, a hunter 334 and 284, a process 12-20 MB resident;
//! /dev/shm held 57 MB in 10,295 files) and rounded up.

use crate::error::IpcError;
use nix::sys::resource::{Resource, getrlimit, setrlimit};

/// What a mission of `n` agent processes needs (upper estimates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Needs {
    pub(crate) world_files: u64,
    pub(crate) agent_files: u64,
    pub(crate) world_maps: u64,
    pub(crate) shm_bytes: u64,
    pub(crate) shm_files: u64,
    pub(crate) memory: u64,
    pub(crate) processes: u64,
}

/// The estimate for `n` agents whose processes need `memory` bytes together
/// (`Params::memory_estimate().processes()`).
pub(crate) fn needs(n: u64, memory: u64) -> Needs {
    Needs {
        world_files: 12 * n + 128,
        agent_files: 3 * n + 128,
        world_maps: 9 * n + 512,
        shm_bytes: 3 * 1024 * n * n + (4 << 20),
        shm_files: n * n / 2 + 64 * n + 256,
        memory,
        processes: n + 2,
    }
}

/// What the machine allows now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limits {
    /// Soft and hard open-file limits of this process.
    pub(crate) files: (u64, u64),
    pub(crate) max_map_count: Option<u64>,
    /// Free bytes and files (inodes) in /dev/shm.
    pub(crate) shm: Option<(u64, u64)>,
    pub(crate) mem_available: Option<u64>,
    /// Soft limit on processes of this user.
    pub(crate) processes: u64,
}

fn read_u64(path: &str) -> Option<u64> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

impl Limits {
    pub(crate) fn of_this_machine() -> Limits {
        let files = getrlimit(Resource::RLIMIT_NOFILE).unwrap_or((1024, 1024));
        let processes = getrlimit(Resource::RLIMIT_NPROC).map_or(u64::MAX, |l| l.0);
        let shm = nix::sys::statvfs::statvfs("/dev/shm").ok().map(|s| {
            (
                s.blocks_available() * s.fragment_size(),
                s.files_available(),
            )
        });
        let mem_available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
            let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
            let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kb * 1024)
        });
        Limits {
            files,
            max_map_count: read_u64("/proc/sys/vm/max_map_count"),
            shm,
            mem_available,
            processes,
        }
    }
}

fn mib(b: u64) -> u64 {
    b.div_ceil(1 << 20)
}

/// What does not fit, one line each (empty: the mission fits).
pub(crate) fn shortfalls(n: u64, need: &Needs, have: &Limits) -> Vec<String> {
    let mut out = Vec::new();
    let files = need.world_files.max(need.agent_files);
    if files > have.files.1 {
        out.push(format!(
            "open files: the world process needs about {files}, the limit is {} (raise it, e.g. \
             `ulimit -n {files}` as root or in /etc/security/limits.conf)",
            have.files.1
        ));
    }
    if let Some(maps) = have.max_map_count
        && need.world_maps > maps
    {
        out.push(format!(
            "memory maps: the world process needs about {}, vm.max_map_count is {maps} (raise \
             it: `sysctl -w vm.max_map_count={}`)",
            need.world_maps, need.world_maps
        ));
    }
    if let Some((bytes, inodes)) = have.shm {
        if need.shm_bytes > bytes {
            out.push(format!(
                "shared memory: the mission needs about {} MiB in /dev/shm, {} MiB are free \
                 (make /dev/shm larger: `mount -o remount,size=...G /dev/shm`)",
                mib(need.shm_bytes),
                mib(bytes)
            ));
        }
        if need.shm_files > inodes {
            out.push(format!(
                "shared memory: the mission needs about {} files in /dev/shm, {inodes} are free \
                 (remount it with more inodes: `mount -o remount,nr_inodes=... /dev/shm`)",
                need.shm_files
            ));
        }
    }
    if let Some(mem) = have.mem_available
        && need.memory > mem
    {
        out.push(format!(
            "memory: {n} agent processes and the world need about {} MiB, {} MiB are available",
            mib(need.memory),
            mib(mem)
        ));
    }
    if need.processes > have.processes {
        out.push(format!(
            "processes: the mission needs {} processes, the limit is {} (`ulimit -u`)",
            need.processes, have.processes
        ));
    }
    out
}

/// Check that `n` agent processes needing `memory` bytes together fit on this machine,
/// raising the soft open-file limit to what they need (up to the hard limit) on the way; the
/// reasons if they do not fit.
pub(crate) fn check(n: u64, memory: u64) -> Result<(), IpcError> {
    let need = needs(n, memory);
    let have = Limits::of_this_machine();
    let files = need.world_files.max(need.agent_files);
    if files > have.files.0 && files <= have.files.1 {
        let _ = setrlimit(Resource::RLIMIT_NOFILE, files, have.files.1);
    }
    let short = shortfalls(n, &need, &have);
    if short.is_empty() {
        return Ok(());
    }
    Err(IpcError::TooLarge {
        agents: n,
        why: short.join("; "),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roomy() -> Limits {
        Limits {
            files: (1024, 1 << 20),
            max_map_count: Some(65530),
            shm: Some((24 << 30, 3_000_000)),
            mem_available: Some(20 << 30),
            processes: u64::MAX,
        }
    }

    #[test]
    fn the_paper_mission_fits_and_each_shortfall_is_named() {
        assert!(shortfalls(6, &needs(6, 50 << 20), &roomy()).is_empty());
        assert!(shortfalls(500, &needs(500, 4 << 30), &roomy()).is_empty());
        let tight = Limits {
            files: (1024, 1024),
            max_map_count: Some(1000),
            shm: Some((1 << 20, 100)),
            mem_available: Some(1 << 20),
            processes: 10,
        };
        let s = shortfalls(150, &needs(150, 2 << 30), &tight);
        assert_eq!(s.len(), 6, "{s:?}");
        assert!(
            s[0].contains("open files") && s[0].contains("ulimit -n 1928"),
            "{s:?}"
        );
        assert!(s[1].contains("vm.max_map_count"), "{s:?}");
        assert!(s[4].contains("memory: 150 agent processes"), "{s:?}");
    }

    #[test]
    fn the_estimates_cover_what_was_measured() {
        // 150 agents, measured here (see the module's doc).
        let n = needs(150, 0);
        assert!(n.world_files >= 1641 && n.agent_files >= 334);
        assert!(n.world_maps >= 1158);
        assert!(n.shm_bytes >= 57 << 20 && n.shm_files >= 10_295);
        // 500 agents (config/swarm.toml), measured here in issue 14: the world held 2,879
        // descriptors and 1,729 maps, hunter 0 43 and 56; /dev/shm held 258 MB in 59,604 files.
        let n = needs(500, 0);
        assert!(n.world_files >= 2_879 && n.agent_files >= 43);
        assert!(n.world_maps >= 1_729);
        assert!(n.shm_bytes >= 258 << 20 && n.shm_files >= 59_604);
    }

    #[test]
    fn the_swarm_fits_this_machine() {
        // The 2-core machine of BENCHMARKS.md: `ulimit -n` 20,000 (soft and hard),
        // vm.max_map_count 65,530, /dev/shm 24 GiB with 3 million inodes, 23 GiB available.
        let here = Limits {
            files: (20_000, 20_000),
            max_map_count: Some(65_530),
            shm: Some((24 << 30, 3_085_432)),
            mem_available: Some(23 << 30),
            processes: u64::MAX,
        };
        assert!(shortfalls(500, &needs(500, 2 << 30), &here).is_empty());
        // With the usual 1,024 open files it says what to raise.
        let usual = Limits {
            files: (1024, 1024),
            ..here
        };
        let s = shortfalls(500, &needs(500, 2 << 30), &usual);
        assert_eq!(s.len(), 1, "{s:?}");
        assert!(s[0].contains("ulimit -n 6128"), "{s:?}");
    }
}
