//! The multi-process runtime: a world-server process and one OS process per agent, talking over
//! iceoryx2 shared memory (`hgmp_shm`), driving the same model and the same tick loop as the
//! in-process engine, so that a mission gives the same bytes either way.
//!
//! The world (`world`) owns the services and runs `hgmp_engine::run` over [`world::IpcWorld`], a
//! `Transport`; agents (`agent`) run `hgmp_engine::host` for themselves; the launcher (`launch`)
//! starts them all and leaves nothing behind. No model rule lives here.

#![forbid(unsafe_code)]

pub mod agent;
pub(crate) mod degraded;
pub mod error;
#[cfg(feature = "fixtures")]
pub mod hostile;
pub mod launch;
pub(crate) mod preflight;
pub mod supervise;
pub mod timings;
pub mod world;

pub use error::{IpcError, Stop};
pub use hgmp_shm::{MissionEnv, MissionFile, ShmError};
