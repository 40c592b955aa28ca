//! The hunter-and-gatherer model of SPEC.md as IO-free state machines.
//!
//! This crate does not read files, clocks or sockets, spawn threads, or draw unseeded randomness:
//! every agent and the world are state machines fed through `handle_*` calls with the tick passed
//! in, and they return what they want to send or do. Transports (in-process or iceoryx2) carry
//! those messages; the results depend only on the parameters and the seed.
//!
//! It is built in four layers, each importing only from those below it
//! (`scripts/check-model-layers` checks it): [`ground`] (plain types), [`maps`] (known maps and
//! searches), [`agents`] (the agents' rules) and [`mission`] (the world, its books and the
//! report). The flat paths re-exported below (`hgmp_model::grid`, `hgmp_model::world`, ...) are
//! for the other crates; inside the model every module is named by its layer's path.
#![forbid(unsafe_code)]

pub mod agents;
pub mod ground;
pub mod maps;
pub mod mission;

pub use agents::{
    allocator, cbba, explore, gatherer, generalist, greedy, hunter, link, ordering, reasoning,
};
pub use ground::{comms, error, grid, ids, limits, map, messages, params, rng, wire};
pub use maps::{distance, frontier, known_map, search, sharing, team_map};
pub use mission::{fault_plan, faults, memory, metrics, world};
