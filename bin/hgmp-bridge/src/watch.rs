//! `hgmp-bridge watch`: the watcher's end of a mission on another host (`hgmp_zenoh::watch`),
//! read-only. It asks the world's host for the mission file and writes it, then every live
//! frame as it comes, then the world's end, to standard output (`hgmp_shm::BridgeSays`), where
//! `hgmp watch --connect` reads and draws them. It ends when the world's token goes, when the
//! parent closes its standard input, or when nobody reads its output.

use crate::parent::Parent;
use crate::{Common, Failure};
use hgmp_shm::BridgeSays;
use hgmp_zenoh::watch::RemoteWatch;
use hgmp_zenoh::{BridgeError, ZenohOpts};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the frames received are handed on (the viewer draws every 20-50 ms).
const PUMP: Duration = Duration::from_millis(20);

pub fn watch(common: Common, connect: Vec<String>, parent: &Parent) -> Result<(), Failure> {
    hgmp_shm::MissionEnv::new(&common.mission).map_err(|e| Failure::Input(e.to_string()))?;
    let opts = ZenohOpts {
        listen: Vec::new(),
        connect,
        config: common.zenoh_config,
    };
    let timeout = Duration::from_millis(common.join_timeout_ms);
    let (file, mut w) =
        RemoteWatch::open(&common.mission, &opts, timeout).map_err(|e| match e {
            BridgeError::Config(_) | BridgeError::Versions(_) => Failure::Input(e.to_string()),
            e => Failure::Run(format!("watching over zenoh: {e}")),
        })?;
    let text =
        serde_json::to_string(&file).map_err(|e| Failure::Run(format!("the mission file: {e}")))?;
    let done = Arc::new(AtomicBool::new(false));
    let asked = done.clone();
    parent.up(move || asked.store(true, Ordering::Relaxed));
    if !parent.say(&BridgeSays::Mission(text)) {
        return Ok(());
    }
    while !done.load(Ordering::Relaxed) {
        for (sent_ns, frame) in w.drain() {
            if !parent.say(&BridgeSays::Frame { sent_ns, frame }) {
                return Ok(());
            }
        }
        if w.world_gone() {
            parent.say(&BridgeSays::WorldGone);
            return Ok(());
        }
        std::thread::sleep(PUMP);
    }
    Ok(())
}
