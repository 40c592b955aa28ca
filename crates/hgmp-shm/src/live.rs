//! The live feed of a running mission, for read-only observers such as `hgmp watch`: the world
//! process publishes each tick's frame (opaque bytes, a postcard `hgmp_record::Frame`) on
//! `hgmp/<mission>/live`, preceded by the wall-clock time it was sent. The feed has its own node
//! (`world-live`) and service, inside the mission's prefix and runtime directory, and is never
//! read by the mission itself: nothing a watcher does (attach, detach, die, lag) can change the
//! mission's course. With nobody subscribed the world only checks the subscriber count.
//!
//! Next to it, `hgmp/<mission>/live/summary` carries a [`LiveSummary`] per tick: a fixed-size
//! `#[repr(C)]` message (type name `hgmp::LiveSummary`) that other languages read without a
//! postcard decoder (docs/live.md; `examples/python/live_summary.py`).

use crate::env::MissionEnv;
use crate::error::ShmError;
use crate::nodes;
use crate::ports::{Pub, S, Sub};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory;
use iceoryx2::service::port_factory::publish_subscribe;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Watchers that may attach to one mission at the same time.
pub(crate) const MAX_WATCHERS: usize = 8;

/// The live service's name under the mission.
pub(crate) const SERVICE: &str = "live";

/// Bytes before the frame: the send time, nanoseconds since the Unix epoch, little-endian.
pub const STAMP: usize = 8;

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The summary service's name under the mission.
pub(crate) const SUMMARY_SERVICE: &str = "live/summary";

/// The version of [`LiveSummary`]'s layout (its `version` field); a change of the layout
/// changes it.
pub(crate) const SUMMARY_VERSION: u32 = 1;

/// One tick of a running mission in a fixed layout, for readers in any language: 48 bytes,
/// alignment 8, little-endian on the machines HGMP runs on, no padding (docs/live.md has the
/// table and a Python `ctypes` twin).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("hgmp::LiveSummary")]
pub struct LiveSummary {
    /// [`SUMMARY_VERSION`].
    pub version: u32,
    /// The tick just completed (1 after the first tick).
    pub tick: u32,
    /// `mission.iterations`: the mission's last tick.
    pub iterations: u32,
    /// Tasks gathered so far (`mission.gathered`).
    pub gathered: u32,
    /// Agents of the mission, and of them alive.
    pub agents: u32,
    pub agents_alive: u32,
    /// 1 in the summary of the mission's last tick, else 0.
    pub finished: u32,
    /// Tasks on the board (announced and not yet agreed) after this tick.
    pub board: u32,
    /// `mission.eta_t` so far: tasks gathered per unit of weighted cost.
    pub eta_t: f64,
    /// When the world sent it, nanoseconds since the Unix epoch.
    pub sent_ns: u64,
}

/// The world's side: the publisher of frames.
pub struct LiveFeed {
    publisher: Pub<[u8]>,
    service: publish_subscribe::PortFactory<S, [u8], ()>,
    summary: Pub<LiveSummary>,
    summary_service: publish_subscribe::PortFactory<S, LiveSummary, ()>,
    _node: Node<S>,
}

impl LiveFeed {
    /// Create the mission's live service (the world process does this once its services exist).
    pub fn create(env: &MissionEnv) -> Result<Self, ShmError> {
        let node = nodes::node(env, "world-live")?;
        let service = node
            .service_builder(&env.service(SERVICE)?)
            .publish_subscribe::<[u8]>()
            .max_publishers(1)
            .max_subscribers(MAX_WATCHERS)
            .max_nodes(MAX_WATCHERS + 1)
            .subscriber_max_buffer_size(4)
            .history_size(1)
            // A slow or dead watcher never blocks the world.
            .enable_safe_overflow(true)
            .create()
            .map_err(|e| ShmError::iox("creating service live", e))?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| ShmError::iox("creating the live publisher", e))?;
        let summary_service = node
            .service_builder(&env.service(SUMMARY_SERVICE)?)
            .publish_subscribe::<LiveSummary>()
            .max_publishers(1)
            .max_subscribers(MAX_WATCHERS)
            .max_nodes(MAX_WATCHERS + 1)
            .subscriber_max_buffer_size(16)
            .history_size(1)
            .enable_safe_overflow(true)
            .create()
            .map_err(|e| ShmError::iox("creating service live/summary", e))?;
        let summary = summary_service
            .publisher_builder()
            .create()
            .map_err(|e| ShmError::iox("creating the live summary publisher", e))?;
        Ok(LiveFeed {
            publisher,
            service,
            summary,
            summary_service,
            _node: node,
        })
    }

    /// Whether any reader of the summary is attached.
    pub fn summary_watched(&self) -> bool {
        self.summary_service
            .dynamic_config()
            .number_of_subscribers()
            > 0
    }

    /// Publish one tick's summary (its `version` and `sent_ns` are filled in here).
    pub fn publish_summary(&mut self, summary: LiveSummary) -> Result<(), ShmError> {
        let summary = LiveSummary {
            version: SUMMARY_VERSION,
            sent_ns: now_ns(),
            ..summary
        };
        self.summary
            .send_copy(summary)
            .map_err(|e| ShmError::iox("sending a live summary", e))?;
        Ok(())
    }

    /// Whether any watcher is attached (if not, there is no need to build a frame).
    pub fn watched(&self) -> bool {
        self.service.dynamic_config().number_of_subscribers() > 0
    }

    /// Publish one frame's bytes, stamped with the current time.
    pub fn publish(&mut self, frame: &[u8]) -> Result<(), ShmError> {
        let stamp = now_ns().to_le_bytes();
        let sample = self
            .publisher
            .loan_slice_uninit(STAMP + frame.len())
            .map_err(|e| ShmError::iox("loaning a live sample", e))?;
        sample
            .write_from_fn(|i| {
                if i < STAMP {
                    stamp[i]
                } else {
                    frame[i - STAMP]
                }
            })
            .send()
            .map_err(|e| ShmError::iox("sending a live sample", e))?;
        Ok(())
    }
}

impl LiveSummary {
    /// The summary of the world after its tick.
    pub fn of(w: &hgmp_model::world::World) -> Self {
        let m = w.report().mission;
        let agents: Vec<_> = w.agents().collect();
        LiveSummary {
            tick: w.tick(),
            iterations: w.params().iterations,
            gathered: m.gathered,
            agents: agents.len() as u32,
            agents_alive: agents
                .iter()
                .filter(|a| w.alive(**a).unwrap_or(false))
                .count() as u32,
            finished: u32::from(w.finished()),
            board: w.board().len() as u32,
            eta_t: m.eta_t,
            ..Default::default()
        }
    }
}

/// One frame as a watcher receives it.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveSample {
    /// The frame's bytes.
    pub frame: Vec<u8>,
    /// Time from the world's send to this receive.
    pub latency: Duration,
}

/// A watcher's side: a subscriber of the live service.
pub struct LiveWatch {
    subscriber: Sub<[u8]>,
    node: Node<S>,
}

impl LiveWatch {
    /// Attach to the mission's live feed, waiting up to `timeout` for the world to create it.
    pub fn open(env: &MissionEnv, timeout: Duration) -> Result<Self, ShmError> {
        let node = nodes::node(env, &format!("watch-{}", std::process::id()))?;
        let name = env.service(SERVICE)?;
        let end = Instant::now() + timeout;
        let service = loop {
            match node
                .service_builder(&name)
                .publish_subscribe::<[u8]>()
                .open()
            {
                Ok(s) => break s,
                Err(e) if Instant::now() >= end => {
                    return Err(ShmError::iox(
                        format!("opening the live feed of mission {}", env.name),
                        e,
                    ));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(|e| ShmError::iox("creating the live subscriber", e))?;
        Ok(LiveWatch { subscriber, node })
    }

    /// Every frame received since the last call, oldest first.
    pub fn drain(&mut self) -> Result<Vec<LiveSample>, ShmError> {
        let mut out = Vec::new();
        while let Some(s) = self
            .subscriber
            .receive()
            .map_err(|e| ShmError::iox("receiving a live frame", e))?
        {
            let bytes = s.payload();
            if bytes.len() < STAMP {
                continue;
            }
            let sent = u64::from_le_bytes(bytes[..STAMP].try_into().expect("8 bytes"));
            out.push(LiveSample {
                frame: bytes[STAMP..].to_vec(),
                latency: Duration::from_nanos(now_ns().saturating_sub(sent)),
            });
        }
        Ok(out)
    }

    /// Whether SIGINT or SIGTERM asked the watcher to stop.
    pub fn termination_requested(&self) -> bool {
        nodes::termination_requested(&self.node)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The layout docs/live.md and the Python example rely on.
    #[test]
    fn the_summary_layout_is_fixed() {
        assert_eq!(std::mem::size_of::<LiveSummary>(), 48);
        assert_eq!(std::mem::align_of::<LiveSummary>(), 8);
        assert_eq!(std::mem::offset_of!(LiveSummary, tick), 4);
        assert_eq!(std::mem::offset_of!(LiveSummary, gathered), 12);
        assert_eq!(std::mem::offset_of!(LiveSummary, finished), 24);
        assert_eq!(std::mem::offset_of!(LiveSummary, eta_t), 32);
        assert_eq!(std::mem::offset_of!(LiveSummary, sent_ns), 40);
    }
}
