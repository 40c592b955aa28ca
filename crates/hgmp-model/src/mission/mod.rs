//! The mission on top: the world (the truth about tiles, tasks and positions, and its books),
//! the report's metrics, the fault schedule and how it is played, and the memory estimate. It may import every layer
//! below; nothing below imports it.

pub mod fault_plan;
pub mod faults;
pub mod memory;
pub mod metrics;
pub mod world;
