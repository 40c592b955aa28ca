//! `hgmp watch` from another host: the world's live feed (`hgmp_shm::LiveFeed`) carried over Zenoh,
//! read-only (the watcher's end runs in `hgmp-bridge watch`, which hands the frames to `hgmp
//! watch` on a pipe). The world's host's bridge subscribes to the feed only while a watcher elsewhere
//! subscribes to `hgmp/<m>/live` (Zenoh's matching status), so that nobody watching costs the
//! world nothing, as on one host; each frame goes out as it came (its send time, then the
//! frame's bytes; an empty frame when the mission is over). A watcher declares one subscriber
//! and asks for the mission file: it puts nothing and answers nothing.

use crate::keys::Keys;
use crate::{BridgeError, ZenohOpts};
use hgmp_shm::{LiveWatch, MissionEnv, MissionFile, STAMP};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};

/// How often the world's host's bridge looks whether a watcher elsewhere came or went.
const LOOK: Duration = Duration::from_millis(250);

/// Frames a watcher's queue holds (it drains them every 20-50 ms).
const QUEUE: usize = 64;

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The world's host's side: the feed relayed while someone elsewhere watches.
pub(crate) struct Relay {
    publisher: zenoh::pubsub::Publisher<'static>,
    feed: Option<LiveWatch>,
    next_look: Instant,
}

impl Relay {
    pub fn new(session: &zenoh::Session, mission: &str) -> Result<Relay, BridgeError> {
        let publisher = session
            .declare_publisher(Keys::new(mission).live())
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring the live publisher", e))?;
        Ok(Relay {
            publisher,
            feed: None,
            next_look: Instant::now(),
        })
    }

    /// Attach to the feed when a watcher elsewhere came, let go when none is left, and send
    /// what came since the last call. A failure here never touches the mission.
    pub fn pump(&mut self, env: &MissionEnv) {
        if Instant::now() >= self.next_look {
            self.next_look = Instant::now() + LOOK;
            let watched = self
                .publisher
                .matching_status()
                .wait()
                .is_ok_and(|s| s.matching());
            match (watched, self.feed.is_some()) {
                // The world makes the feed at its first tick: until then this fails, quietly.
                (true, false) => self.feed = LiveWatch::open(env, Duration::ZERO).ok(),
                (false, true) => self.feed = None,
                _ => {}
            }
        }
        let Some(feed) = &mut self.feed else { return };
        let Ok(samples) = feed.drain() else { return };
        for s in samples {
            let sent = now_ns().saturating_sub(s.latency.as_nanos() as u64);
            let mut bytes = Vec::with_capacity(STAMP + s.frame.len());
            bytes.extend_from_slice(&sent.to_le_bytes());
            bytes.extend_from_slice(&s.frame);
            if self.publisher.put(bytes).wait().is_err() {
                tracing::debug!("cannot relay a live frame");
            }
        }
    }
}

/// A watcher on another host.
pub struct RemoteWatch {
    frames: Subscriber<FifoChannelHandler<Sample>>,
    world: Subscriber<FifoChannelHandler<Sample>>,
    session: zenoh::Session,
    seen_world: bool,
    world_gone: bool,
}

impl RemoteWatch {
    /// Connect (`opts`), subscribe to the mission's live feed and ask the world's host for the
    /// mission file, waiting up to `timeout` for it.
    pub fn open(
        mission: &str,
        opts: &ZenohOpts,
        timeout: Duration,
    ) -> Result<(MissionFile, RemoteWatch), BridgeError> {
        MissionEnv::new(mission)?;
        let args = crate::BridgeArgs {
            mission: mission.into(),
            side: crate::Side::Remote { local: vec![] },
            zenoh: opts.clone(),
            join_timeout: timeout,
            rejoin_for: Duration::ZERO,
        };
        let session = crate::session::open(&args)?;
        let keys = Keys::new(mission);
        let frames = session
            .declare_subscriber(keys.live())
            .with(zenoh::handlers::FifoChannel::new(QUEUE))
            .wait()
            .map_err(|e| BridgeError::zenoh("subscribing to the live feed", e))?;
        let world = session
            .liveliness()
            .declare_subscriber(keys.alive("world"))
            .history(true)
            .with(zenoh::handlers::FifoChannel::new(16))
            .wait()
            .map_err(|e| BridgeError::zenoh("watching the world", e))?;
        let file = crate::mission::fetch(&session, &keys.mission(), mission, timeout)?;
        Ok((
            file,
            RemoteWatch {
                frames,
                world,
                session,
                seen_world: false,
                world_gone: false,
            },
        ))
    }

    /// Every frame received since the last call, oldest first: when the world's host sent it
    /// (nanoseconds since the Unix epoch) and its bytes (bytes too short to be one are
    /// dropped, as on one host).
    pub fn drain(&mut self) -> Vec<(u64, Vec<u8>)> {
        let mut out = Vec::new();
        // Bounded: at most what the channel holds.
        while let Ok(Some(s)) = self.frames.try_recv() {
            let bytes = s.payload().to_bytes();
            let Some((stamp, frame)) = bytes.split_first_chunk::<STAMP>() else {
                continue;
            };
            out.push((u64::from_le_bytes(*stamp), frame.to_vec()));
        }
        out
    }

    /// Whether the world's token went (the mission is over or out of reach for good).
    pub fn world_gone(&mut self) -> bool {
        while let Ok(Some(s)) = self.world.try_recv() {
            match s.kind() {
                SampleKind::Put => self.seen_world = true,
                SampleKind::Delete => self.world_gone = self.seen_world,
            }
        }
        self.world_gone
    }
}

impl Drop for RemoteWatch {
    fn drop(&mut self) {
        let _ = self.session.close().wait();
    }
}
