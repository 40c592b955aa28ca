//! `hgmp clean`: remove what dead missions left on this machine (`hgmp_shm::sweep`) and say
//! what was removed and what was left alone, and why. A live mission's files are never touched,
//! so it is safe beside running missions; every world does the same as it starts.

use crate::Failure;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct CleanArgs {
    /// Also say which missions were left alone, and why.
    #[arg(long, short)]
    pub verbose: bool,
}

pub fn clean(args: CleanArgs) -> Result<(), Failure> {
    let root = hgmp_shm::runtime_root();
    let swept = hgmp_shm::sweep(&root);
    let mut out = String::new();
    for s in &swept.removed {
        out.push_str(&format!(
            "removed {}: {}\n",
            what(&s.mission),
            paths(&s.paths)
        ));
    }
    if swept.removed.is_empty() {
        out.push_str(&format!(
            "nothing to remove: no dead mission under {} or in /dev/shm\n",
            root.display()
        ));
    }
    if args.verbose {
        for k in &swept.kept {
            out.push_str(&format!("left {}: {}\n", what(&k.mission), k.why));
        }
    }
    crate::say_out(&out);
    Ok(())
}

/// A mission by name, or a mission of another runtime folder by its shared memory's prefix.
fn what(mission: &str) -> String {
    if mission.starts_with("hgmp_") && mission.ends_with('_') {
        format!("the shared memory {mission}* (a mission of another runtime folder)")
    } else {
        format!("mission {mission}")
    }
}

/// The paths removed: those in `/dev/shm` counted, the others named.
fn paths(paths: &[PathBuf]) -> String {
    let shm = paths
        .iter()
        .filter(|p| p.starts_with(Path::new("/dev/shm")))
        .count();
    let mut parts: Vec<String> = paths
        .iter()
        .filter(|p| !p.starts_with(Path::new("/dev/shm")))
        .map(|p| p.display().to_string())
        .collect();
    if shm > 0 {
        parts.insert(
            0,
            format!(
                "{shm} entr{} in /dev/shm",
                if shm == 1 { "y" } else { "ies" }
            ),
        );
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_was_removed_is_counted_or_named() {
        let removed = [
            PathBuf::from("/dev/shm/hgmp_0123456789ab_iox"),
            PathBuf::from("/dev/shm/hgmp_0123456789ab_x"),
            PathBuf::from("/tmp/hgmp/m"),
            PathBuf::from("/tmp/hgmp/m.lock"),
        ];
        assert_eq!(
            paths(&removed),
            "2 entries in /dev/shm, /tmp/hgmp/m, /tmp/hgmp/m.lock"
        );
        assert_eq!(what("m"), "mission m");
        assert!(what("hgmp_0123456789ab_").contains("another runtime folder"));
    }
}
