//! Agents on several hosts: a mission's iceoryx2 services carried between hosts over Zenoh.
//!
//! On one host nothing changes: agents and the world talk over iceoryx2 shared memory and no
//! Zenoh code runs. When agents live on other hosts, each host runs one **bridge** (a process
//! of its own, `hgmp-bridge`, which `hgmp world --listen`, `hgmp <agent> --connect` and `hgmp
//! bridge` start; [`spawn`] runs it on a thread of that process) that stands in, on its own
//! host's shared memory, for every agent that is not there:
//!
//! - on the world's host ([`Side::Home`]), a *proxy* per remote agent: an iceoryx2 node of the
//!   agent's own name that publishes the agent's messages on `up`, its readiness on `ready`,
//!   a gatherer's messages to the other gatherers on `peer`, serves its `gatherer/<j>`
//!   requests, and listens on its `ev/<slot>`; the world sees an
//!   ordinary local agent (its JOIN carries pid 0: no local process to watch);
//! - on another host ([`Side::Remote`]), a proxy world (node `world`: the mission file, every
//!   service, the `phase`, `obs` and `board` publishers) and a proxy per agent elsewhere.
//!
//! Between bridges: one ordered stream each way (`hgmp/<m>/down` from the world's host,
//! `hgmp/<m>/up` from the others; [`codec::Frame`]), a queryable per gatherer for requests and
//! their responses (`hgmp/<m>/gatherer/<j>`), a queryable for the mission file, and liveliness
//! tokens. The model, the agents and the world are the same code as on one host; the world's
//! barrier orders every result by slot, so the results are the same bytes.
//! `docs/architecture.md` ("Agents on several hosts") explains the choice.
//!
//! Each end is a short loop (`home/mod.rs`, `remote/mod.rs`) around a state machine
//! (`home/machine.rs`, `remote/machine.rs`) that takes typed events and returns actions, with
//! the checks of who may speak for a slot in `gate.rs`; all three are tested without a port or
//! a network. The bridge uses only `hgmp_shm`'s face of a mission's shared memory, never the
//! runtime (`hgmp-ipc`).

#![forbid(unsafe_code)]

mod both;
pub mod codec;
mod gate;
mod handshake;
mod home;
#[cfg(feature = "fixtures")]
pub mod hostile;
mod keys;
mod mission;
mod net;
#[cfg(feature = "fixtures")]
pub mod older;
mod proxy;
mod reach;
mod remote;
mod requests;
mod session;
mod waits;
mod wake;
pub mod watch;

pub use handshake::{Mismatch, USE_ONE_BUILD, Versions};
pub use session::ZenohOpts;

use hgmp_model::messages::AgentId;
use hgmp_shm::ShmError;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Why a bridge could not run.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("the zenoh config: {0}")]
    Config(String),
    #[error(transparent)]
    Shm(#[from] ShmError),
    #[error("{0} is not an agent of mission {1}")]
    NotAnAgent(AgentId, String),
    #[error("no gatherer {0}")]
    NoGatherer(u32),
    #[error(
        "no world of mission {0} answered over zenoh within {1} ms (is it started with --listen, and is --connect its address?)"
    )]
    NoWorld(String, u128),
    #[error("the mission file from the world's host: {0}")]
    BadMissionFile(String),
    /// The world's host is of another build (the mission reply's versions).
    #[error(transparent)]
    Versions(#[from] Mismatch),
    #[error("the wake-up socket: {0}")]
    Wake(String),
}

impl BridgeError {
    pub(crate) fn zenoh(what: &str, e: impl std::fmt::Display) -> Self {
        BridgeError::Zenoh(format!("{what}: {e}"))
    }
}

/// Which end of the mission a bridge is.
#[derive(Clone, Debug)]
pub enum Side {
    /// On the world's host: stand in for these agents, which join from other hosts, and tell
    /// the world through the mission's bells file (`hgmp_shm::Away`) which of them are gone and
    /// how many messages from the network were refused.
    Home { remote: Vec<AgentId> },
    /// On another host: these agents run here; the world and the others are elsewhere.
    Remote { local: Vec<AgentId> },
}

/// What a bridge needs.
#[derive(Clone, Debug)]
pub struct BridgeArgs {
    pub mission: String,
    pub side: Side,
    pub zenoh: ZenohOpts,
    /// How long to wait for the world (its services at home, its answer over Zenoh remotely).
    pub join_timeout: Duration,
    /// On another host: how long to wait for the world's host to come back when its
    /// liveliness token goes without the mission's end (a partition), before this host's
    /// agents are told to leave; zero: at once. A world's host that refuses the connection
    /// (up, with no world listening) is left at once. Not used on the world's host.
    pub rejoin_for: Duration,
}

/// The default of `--rejoin-for`: long enough for a robot out of Wi-Fi range for a while,
/// short enough that agents whose world's host is really gone do not linger.
pub const DEFAULT_REJOIN_FOR: Duration = Duration::from_secs(60);

/// A bridge running on its own thread.
pub struct BridgeHandle {
    stop: Arc<AtomicBool>,
    poke: wake::Poke,
    thread: Option<std::thread::JoinHandle<Result<(), BridgeError>>>,
}

/// What asks a running bridge to end, from any thread (as [`BridgeHandle::finish`] does,
/// without waiting).
#[derive(Clone)]
pub struct Stopper {
    stop: Arc<AtomicBool>,
    poke: wake::Poke,
}

impl Stopper {
    /// Ask the bridge to end (it finishes what it forwards and cleans up).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
        self.poke.poke();
    }
}

impl BridgeHandle {
    /// What asks this bridge to end from another thread.
    pub fn stopper(&self) -> Stopper {
        Stopper {
            stop: self.stop.clone(),
            poke: self.poke.clone(),
        }
    }

    /// Whether the bridge has ended (the mission finished, or it failed).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Ask the bridge to end (it finishes what it forwards, cleans up) and wait for it.
    pub fn finish(mut self) -> Result<(), BridgeError> {
        self.stop.store(true, Ordering::Relaxed);
        self.poke.poke();
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(BridgeError::Zenoh("the bridge thread panicked".into())),
            None => Ok(()),
        }
    }

    /// Wait for the bridge to end on its own.
    pub fn join(mut self) -> Result<(), BridgeError> {
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(BridgeError::Zenoh("the bridge thread panicked".into())),
            None => Ok(()),
        }
    }
}

impl Drop for BridgeHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        self.poke.poke();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// What a bridge's thread starts with: its side, and on another host the mission file.
enum End {
    Home(Vec<AgentId>),
    Remote(Vec<AgentId>, hgmp_shm::MissionFile),
}

/// Start a bridge on a thread of this process. The Zenoh session is opened first (so that a
/// bad config or endpoint is an error here, not later on the thread), and on another host the
/// mission file fetched from the world's host, its versions checked (so that a world's host of
/// another build is refused here, at once, not by a join timeout of this host's agents).
pub fn spawn(args: BridgeArgs) -> Result<BridgeHandle, BridgeError> {
    let session = session::open(&args)?;
    let end = match &args.side {
        Side::Home { remote } => End::Home(remote.clone()),
        Side::Remote { local } => End::Remote(local.clone(), remote::fetch(&args, &session)?),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let wake = wake::Wake::new()?;
    let poke = wake.poke();
    let flag = stop.clone();
    let thread = std::thread::Builder::new()
        .name("zenoh-bridge".into())
        .spawn(move || match end {
            End::Home(remote) => home::run(&args, &remote, session, wake, flag),
            End::Remote(local, file) => remote::run(&args, &local, file, session, wake, flag),
        })
        .map_err(|e| BridgeError::Wake(format!("starting the bridge thread: {e}")))?;
    Ok(BridgeHandle {
        stop,
        poke,
        thread: Some(thread),
    })
}
