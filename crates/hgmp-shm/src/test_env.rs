//! A mission of its own for a unit test, under a temporary root.

use crate::env::MissionEnv;

/// A mission under a temporary root, removed (its files in /dev/shm too) when the test ends,
/// even by a panic.
pub(crate) struct Env {
    env: MissionEnv,
    /// Held as a world holds its name: another process's sweep leaves this mission alone.
    _lock: crate::lock::MissionLock,
    _root: tempfile::TempDir,
}

impl std::ops::Deref for Env {
    type Target = MissionEnv;
    fn deref(&self) -> &MissionEnv {
        &self.env
    }
}

impl Drop for Env {
    fn drop(&mut self) {
        self.env.cleanup();
    }
}

pub(crate) fn env() -> Env {
    let root = tempfile::tempdir().unwrap();
    let env = MissionEnv::in_root(&crate::env::unique_name(), root.path()).unwrap();
    let lock = crate::lock::MissionLock::acquire(root.path(), &env.name).unwrap();
    Env {
        env,
        _lock: lock,
        _root: root,
    }
}
