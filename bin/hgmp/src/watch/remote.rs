//! `hgmp watch --connect`: the frames of a mission on another host, from `hgmp-bridge watch`
//! (`crate::bridge_proc`), which subscribes to them over Zenoh and writes the mission file,
//! each frame and the world's end on its standard output. Read-only as on one host: the
//! bridge puts nothing and answers nothing.

use super::WatchArgs;
use crate::Failure;
use crate::bridge_proc::BridgeProc;
use hgmp_shm::{BridgeSays, LiveSample, MissionFile};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// How long the bridge may take beyond the watch's own timeout to come up or send the file.
const MARGIN: Duration = Duration::from_secs(10);

/// The watcher's bridge and what it said of the world.
pub struct RemoteFeed {
    bridge: BridgeProc,
    world_gone: bool,
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

impl RemoteFeed {
    /// Start the bridge (`--connect`, `--zenoh-config`) and take the mission file it asked the
    /// world's host for, within `timeout`.
    pub fn open(args: &WatchArgs, timeout: Duration) -> Result<(MissionFile, RemoteFeed), Failure> {
        let mut a = vec!["--mission".to_string(), args.mission.clone()];
        for e in &args.connect {
            a.extend(["--connect".to_string(), e.clone()]);
        }
        if let Some(f) = &args.zenoh_config {
            a.extend(["--zenoh-config".to_string(), f.display().to_string()]);
        }
        a.extend(["--join-timeout-ms".into(), timeout.as_millis().to_string()]);
        let mut bridge = BridgeProc::start("watch", &a, timeout + MARGIN)?;
        let file = match bridge.next_within(MARGIN)? {
            Some(BridgeSays::Mission(text)) => serde_json::from_str::<MissionFile>(&text)
                .map_err(|e| Failure::Run(anyhow::anyhow!("the mission file over zenoh: {e}")))?,
            other => {
                return Err(Failure::Run(anyhow::anyhow!(
                    "the watcher's bridge sent {other:?} instead of the mission file"
                )));
            }
        };
        if file.name != args.mission {
            return Err(Failure::Run(anyhow::anyhow!(
                "the mission file over zenoh is of mission {}",
                file.name
            )));
        }
        let feed = RemoteFeed {
            bridge,
            world_gone: false,
        };
        Ok((file, feed))
    }

    /// Every frame received since the last call, oldest first (with how long it took since
    /// the world's host sent it). A bridge that ended, or failed, ends the feed as the
    /// world's end does (its failure logged).
    pub fn drain(&mut self) -> Result<Vec<LiveSample>, Failure> {
        let mut out = Vec::new();
        while !self.world_gone {
            match self.bridge.next() {
                Ok(Some(BridgeSays::Frame { sent_ns, frame })) => out.push(LiveSample {
                    frame,
                    latency: Duration::from_nanos(now_ns().saturating_sub(sent_ns)),
                }),
                Ok(Some(BridgeSays::WorldGone)) => self.world_gone = true,
                Ok(Some(_)) => {}
                Ok(None) if self.bridge.ended() => self.world_gone = true,
                Ok(None) => break,
                Err(Failure::Input(e)) => return Err(Failure::Input(e)),
                Err(e) => {
                    if let Failure::Run(e) = e {
                        tracing::warn!("{e:#}");
                    }
                    self.world_gone = true;
                }
            }
        }
        Ok(out)
    }

    /// Whether the world's token went (the mission is over or out of reach for good).
    pub fn world_gone(&self) -> bool {
        self.world_gone
    }
}
