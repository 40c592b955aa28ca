//! The hunter-and-gatherer model of SPEC.md as IO-free state machines.
//!
//! This crate does not read files, clocks or sockets, spawn threads, or draw unseeded randomness:
//! every agent and the world are state machines fed through `handle_*` calls with the tick passed
//! in, and they return what they want to send or do. Transports (in-process or iceoryx2) carry
//! those messages; the results depend only on the parameters and the seed.
#![forbid(unsafe_code)]

pub mod comms;
pub mod distance;
pub mod error;
pub mod explore;
pub mod faults;
pub mod frontier;
pub mod gatherer;
pub mod generalist;
pub mod grid;
pub mod hunter;
pub mod known_map;
pub mod limits;
pub mod link;
pub mod map;
pub mod memory;
pub mod messages;
pub mod metrics;
pub mod ordering;
pub mod params;
pub mod reasoning;
pub mod rng;
pub mod search;
mod sightings;
pub mod team_map;
pub mod wire;
pub mod world;
