//! The mission file over Zenoh: the world's host's bridge answers for it on `hgmp/<m>/mission`,
//! and whoever joins from another host (a bridge, a watcher, the hostile fixture) asks.

use crate::BridgeError;
use hgmp_shm::MissionFile;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Ask the world's host for the mission file on `key` until `timeout`.
pub(crate) fn fetch(
    session: &zenoh::Session,
    key: &str,
    mission: &str,
    timeout: Duration,
) -> Result<MissionFile, BridgeError> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        let replies = session
            .get(key)
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(|e| BridgeError::zenoh("asking for the mission", e))?;
        // Bounded: the query ends after its timeout.
        while let Ok(reply) = replies.recv() {
            let Ok(sample) = reply.result() else { continue };
            return read(&sample.payload().to_bytes(), mission);
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(BridgeError::NoWorld(mission.into(), timeout.as_millis()))
}

/// A mission file of `mission` from the bytes of a reply.
fn read(bytes: &[u8], mission: &str) -> Result<MissionFile, BridgeError> {
    if bytes.len() > hgmp_config::files::CONFIG.bytes as usize * 4 {
        return Err(BridgeError::BadMissionFile("too large".into()));
    }
    let file: MissionFile =
        serde_json::from_slice(bytes).map_err(|e| BridgeError::BadMissionFile(e.to_string()))?;
    if file.name != mission {
        return Err(BridgeError::BadMissionFile(format!(
            "it is of mission {}",
            file.name
        )));
    }
    Ok(file)
}

/// The text the world's host answers with.
pub(crate) fn text(file: &MissionFile) -> Result<String, BridgeError> {
    serde_json::to_string(file).map_err(|e| BridgeError::BadMissionFile(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reply_is_the_mission_file_of_this_mission_or_an_error() {
        let file = MissionFile {
            name: "m1".into(),
            config_text: String::new(),
            base_dir: ".".into(),
            overrides: vec![],
            world_pid: 1,
            world_start: 2,
            timings: false,
        };
        let t = text(&file).unwrap();
        assert_eq!(read(t.as_bytes(), "m1").unwrap(), file);
        let other = read(t.as_bytes(), "m2").unwrap_err().to_string();
        assert!(other.contains("it is of mission m1"), "{other}");
        assert!(read(b"{", "m1").is_err());
        let big = vec![b' '; hgmp_config::files::CONFIG.bytes as usize * 4 + 1];
        assert!(
            read(&big, "m1")
                .unwrap_err()
                .to_string()
                .contains("too large")
        );
    }
}
