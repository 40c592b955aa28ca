//! A world's host of a build older than the versions handshake, for tests (feature
//! `fixtures`): a Zenoh peer that listens and answers the mission's key with the mission file
//! alone, as such a build's bridge does. Two builds cannot run in one test; this is the older
//! one's side of the wire, so that the newer one's refusal can be checked end to end.

use crate::keys::Keys;
use crate::{BridgeArgs, BridgeError, Side, ZenohOpts};
use hgmp_shm::MissionFile;
use std::time::Duration;
use zenoh::Wait;

/// The older world's host, answering while it lives.
pub struct OlderWorldHost {
    _queryable: zenoh::query::Queryable<()>,
    _session: zenoh::Session,
}

impl OlderWorldHost {
    /// Listen on `endpoint` (`tcp/127.0.0.1:PORT`) and answer for `file`'s mission.
    pub fn start(file: &MissionFile, endpoint: &str) -> Result<OlderWorldHost, BridgeError> {
        let args = BridgeArgs {
            mission: file.name.clone(),
            side: Side::Home { remote: vec![] },
            zenoh: ZenohOpts {
                listen: vec![endpoint.into()],
                ..Default::default()
            },
            join_timeout: Duration::from_secs(10),
            rejoin_for: Duration::ZERO,
        };
        let session = crate::session::open(&args)?;
        let key = Keys::new(&file.name).mission();
        let reply =
            serde_json::to_string(file).map_err(|e| BridgeError::BadMissionFile(e.to_string()))?;
        let answer = key.clone();
        let queryable = session
            .declare_queryable(key)
            .callback(move |q| {
                let _ = q.reply(&answer, reply.clone()).wait();
            })
            .wait()
            .map_err(|e| BridgeError::zenoh("declaring the mission's queryable", e))?;
        Ok(OlderWorldHost {
            _queryable: queryable,
            _session: session,
        })
    }
}
