//! The Zenoh session of a bridge: its config from the command line (`--listen`, `--connect`,
//! `--zenoh-config FILE`), with multicast scouting off unless the file turns it on: a mission
//! joins only the endpoints it is told to.

use crate::{BridgeArgs, BridgeError, Side};
use std::path::PathBuf;
use zenoh::Wait;

/// Where a bridge listens and what it connects to.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ZenohOpts {
    /// Endpoints to listen on (`tcp/0.0.0.0:7447`).
    pub listen: Vec<String>,
    /// Endpoints to connect to (`tcp/HOST:7447`).
    pub connect: Vec<String>,
    /// A Zenoh JSON5 config file, read first; the options above are added to it.
    pub config: Option<PathBuf>,
}

impl ZenohOpts {
    /// Whether anything asks for Zenoh at all (if not, no Zenoh code runs).
    pub fn wanted(&self) -> bool {
        !self.listen.is_empty() || !self.connect.is_empty() || self.config.is_some()
    }
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items
        .iter()
        .map(|e| serde_json::Value::String(e.clone()).to_string())
        .collect();
    format!("[{}]", quoted.join(","))
}

/// The Zenoh config of a bridge on `side`.
pub(crate) fn config(opts: &ZenohOpts, side: &Side) -> Result<zenoh::Config, BridgeError> {
    let bad = |e: zenoh::Error| BridgeError::Config(e.to_string());
    let (mut c, file_text) = match &opts.config {
        Some(path) => {
            let text = hgmp_config::files::read_text(path, hgmp_config::files::CONFIG)
                .map_err(|e| BridgeError::Config(format!("{}: {e}", path.display())))?;
            let c = zenoh::Config::from_file(path)
                .map_err(|e| BridgeError::Config(format!("{}: {e}", path.display())))?;
            (c, text)
        }
        None => (zenoh::Config::default(), String::new()),
    };
    if !file_text.contains("mode") {
        // The world's host is where the others connect; the others are its clients, so
        // every message between two hosts goes through the world's host, in order.
        let mode = match side {
            Side::Home { .. } => "\"peer\"",
            Side::Remote { .. } => "\"client\"",
        };
        c.insert_json5("mode", mode).map_err(bad)?;
    }
    if !file_text.contains("multicast") {
        c.insert_json5("scouting/multicast/enabled", "false")
            .map_err(bad)?;
    }
    if !opts.listen.is_empty() {
        c.insert_json5("listen/endpoints", &json_list(&opts.listen))
            .map_err(bad)?;
    }
    if !opts.connect.is_empty() {
        c.insert_json5("connect/endpoints", &json_list(&opts.connect))
            .map_err(bad)?;
    }
    Ok(c)
}

/// Open the bridge's session.
pub(crate) fn open(args: &BridgeArgs) -> Result<zenoh::Session, BridgeError> {
    let c = config(&args.zenoh, &args.side)?;
    // A client whose world's host is not up yet: try again until the join timeout.
    let end = std::time::Instant::now() + args.join_timeout;
    loop {
        match zenoh::open(c.clone()).wait() {
            Ok(s) => return Ok(s),
            Err(e)
                if std::time::Instant::now() >= end || matches!(args.side, Side::Home { .. }) =>
            {
                return Err(BridgeError::zenoh("opening the session", e));
            }
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(250)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_and_scouting_go_into_the_config() {
        let opts = ZenohOpts {
            listen: vec!["tcp/127.0.0.1:0".into()],
            connect: vec![],
            config: None,
        };
        let home = Side::Home { remote: vec![] };
        let c = config(&opts, &home).unwrap();
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert!(
            c.get_json("listen/endpoints")
                .unwrap()
                .contains("tcp/127.0.0.1:0")
        );
        assert_eq!(c.get_json("mode").unwrap(), "\"peer\"");
    }

    #[test]
    fn a_bad_endpoint_or_file_is_an_error_not_a_panic() {
        let opts = ZenohOpts {
            listen: vec!["no-such-proto/x".into()],
            ..Default::default()
        };
        let args = BridgeArgs {
            mission: "m".into(),
            side: Side::Home { remote: vec![] },
            zenoh: opts,
            join_timeout: std::time::Duration::from_secs(1),
            rejoin_for: std::time::Duration::ZERO,
        };
        assert!(open(&args).is_err());
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("z.json5");
        std::fs::write(&f, "{ mode: 12 ").unwrap();
        let opts = ZenohOpts {
            config: Some(f),
            ..Default::default()
        };
        assert!(config(&opts, &Side::Remote { local: vec![] }).is_err());
    }
}
