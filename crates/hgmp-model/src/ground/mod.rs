//! The ground floor: plain types every other layer builds on (tiles and the grid, ids, the
//! parameters and their limits, messages, the network's parameters, draws and counts, the random
//! streams, the wire's hash, map files, protocol errors). It imports nothing else of the model.

pub mod comms;
pub mod error;
pub mod grid;
pub mod ids;
pub mod limits;
pub mod map;
pub mod messages;
pub mod params;
pub mod rng;
pub mod wire;
