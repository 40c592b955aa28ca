//! The mission file over Zenoh: the world's host's bridge answers for it on `hgmp/<m>/mission`,
//! and whoever joins from another host (a bridge, a watcher, the hostile fixture) asks. The
//! reply carries the world's host's versions too, and is refused if they are not this build's
//! (`handshake.rs`).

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
    let file = serde_json::from_slice::<MissionFile>(bytes);
    // The versions first: another build's file may not even parse here, and that is why.
    match (file, crate::handshake::check(bytes)) {
        (Ok(_), Err(m)) | (Err(_), Err(m @ crate::handshake::Mismatch::Differ { .. })) => {
            Err(BridgeError::Versions(m))
        }
        (Err(e), _) => Err(BridgeError::BadMissionFile(e.to_string())),
        (Ok(file), Ok(())) => check_name(file, mission),
    }
}

/// `file`, if it is of `mission`.
fn check_name(file: MissionFile, mission: &str) -> Result<MissionFile, BridgeError> {
    if file.name != mission {
        return Err(BridgeError::BadMissionFile(format!(
            "it is of mission {}",
            file.name
        )));
    }
    Ok(file)
}

/// The text the world's host answers with: the mission file's JSON and this build's versions.
pub(crate) fn text(file: &MissionFile) -> Result<String, BridgeError> {
    let json =
        serde_json::to_string(file).map_err(|e| BridgeError::BadMissionFile(e.to_string()))?;
    Ok(crate::handshake::reply(&json))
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
        // The file's own bytes as before, the versions after them.
        let plain = serde_json::to_string(&file).unwrap();
        assert!(t.starts_with(plain.strip_suffix('}').unwrap()), "{t}");
        assert!(t.ends_with(&format!(
            "\"bridge_version\":\"{}\"}}",
            env!("CARGO_PKG_VERSION")
        )));
        assert_eq!(read(t.as_bytes(), "m1").unwrap(), file);
        // An older remote, which knows no versions, reads the same file from it.
        assert_eq!(serde_json::from_str::<MissionFile>(&t).unwrap(), file);
        // An older world's host's reply (the file alone) is refused, saying why.
        let old = read(plain.as_bytes(), "m1").unwrap_err();
        assert!(matches!(old, BridgeError::Versions(_)), "{old}");
        assert!(old.to_string().contains("older build"), "{old}");
        // Another build's file this one cannot read: its versions are the reason given.
        let newer = t.replace("\"world_pid\":1", "\"world_pid\":\"one\"");
        let newer = newer.replace(
            &format!("\"frame_version\":{}", crate::codec::FRAME_VERSION),
            "\"frame_version\":999",
        );
        let e = read(newer.as_bytes(), "m1").unwrap_err().to_string();
        assert!(e.contains("bridge frames 999"), "{e}");
        // Its versions the same, but a file this build cannot read: said as before.
        let broken = t.replace("\"world_pid\":1", "\"world_pid\":\"one\"");
        let e = read(broken.as_bytes(), "m1").unwrap_err();
        assert!(matches!(e, BridgeError::BadMissionFile(_)), "{e}");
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
