//! What the processes of a mission share on one host, and nothing of what they do with it: the
//! mission's name and files (`env`, `lock`; `sweep` removes what dead missions left), its
//! iceoryx2 nodes and services (`nodes`, `services`), the doorbells through which the processes
//! wake each other (`bells`), the frontier field the world publishes for its hunters (`fields`),
//! the live feed for watchers (`live`), the one header check every port makes (`wire`), what the
//! world's host's bridge tells the world (`away`, in the bells file) and what a bridge process
//! tells the process that started it (`link`). The runtime (`hgmp-ipc`) and the bridges between
//! hosts (`hgmp-zenoh`, the `hgmp-bridge` binary) are built on this face; everything else here
//! is the crate's own.

// Mapping files shared with other processes (`mapping`) and reading them through raw pointers
// (`bells`: a futex word per process; `fields`: the frontier field) is the workspace's only
// unsafe code; each of the three modules allows it for itself.
mod away;
#[allow(unsafe_code)]
mod bells;
mod env;
mod error;
#[allow(unsafe_code)]
mod fields;
mod link;
mod live;
mod liveness;
mod lock;
#[allow(unsafe_code)]
mod mapping;
mod nodes;
mod ports;
mod services;
mod stale;
mod stillborn;
mod sweep;
mod wire;

#[cfg(test)]
mod test_env;

pub use away::Away;
pub use bells::{Bell, Bells, Door, Waiter};
pub use env::{MissionEnv, MissionFile, base_dir_of, runtime_root, unique_name};
pub use error::ShmError;
pub use fields::{FieldReader, FieldWriter};
pub use link::BridgeSays;
pub use live::{LiveFeed, LiveSample, LiveSummary, LiveWatch, STAMP};
pub use liveness::ProcId;
pub use lock::MissionLock;
pub use nodes::{
    Census, WORLD, agent_node_name, agents_alive, census, named_alive, node, node_alive, node_pids,
    pid_of_named, pid_of_node, termination_requested,
};
pub use ports::{PeerFactory, Pub, PubSub, Rr, RrClient, RrServer, S, Sub};
pub use services::{
    Services, Sizes, UpSub, bell, create, create_peers, listener, open_gatherer, open_pubsub,
    open_slices, open_up, open_up_all, up_shard,
};
pub use stale::port_or_clean;
pub use stillborn::watch as watch_stillborn;
pub use sweep::{Kept, Sweep, Swept, sweep};
pub use wire::fits;
