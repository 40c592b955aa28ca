//! The multi-process runtime: a world-server process and one OS process per agent, talking over
//! iceoryx2 shared memory, driving the same model and the same tick loop as the in-process
//! engine, so that a mission gives the same bytes either way.
//!
//! The world (`world`) owns the services and runs `hgmp_engine::run` over [`world::IpcWorld`], a
//! `Transport`; agents (`agent`) run `hgmp_engine::host` for themselves; the launcher (`launch`)
//! starts them all and leaves nothing behind. No model rule lives here.

pub mod agent;
pub mod away;
// The workspace's only unsafe code: mapping a file shared with other processes (`shm`), and
// reading the bells file's atomics and the frontier field file (`fields`).
#[allow(unsafe_code)]
pub mod bells;
pub mod degraded;
pub mod env;
pub mod error;
#[allow(unsafe_code)]
pub mod fields;
#[cfg(feature = "fixtures")]
pub mod hostile;
pub mod launch;
pub mod live;
pub mod liveness;
pub mod lock;
pub mod preflight;
pub mod services;
#[allow(unsafe_code)]
pub mod shm;
pub mod stale;
pub mod supervise;
#[cfg(test)]
mod test_env;
pub mod timings;
pub mod wire;
pub mod world;

pub use env::{MissionEnv, MissionFile};
pub use error::{IpcError, Stop};
