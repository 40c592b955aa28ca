//! Bridges of two builds refuse each other at once, saying why. The world's host's mission reply
//! carries its [`Versions`] (flat JSON fields beside the mission file's, which an older remote
//! ignores); whoever fetches it refuses a reply whose versions differ from its own, or that
//! has none (an older world's host). The other way, the world's host names once per remote
//! slot the protocol version of frames from another build ([`OtherBuilds`]).

use crate::codec::FRAME_VERSION;
use hgmp_proto::PROTOCOL_VERSION;

/// What to do about two builds.
pub const USE_ONE_BUILD: &str = "use one build of hgmp and hgmp-bridge on every host";

/// Longest bridge version a reply may carry (anything longer is garbage, not a version).
const MAX_VERSION_TEXT: usize = 64;

/// The wire versions of a bridge's build.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Versions {
    /// `hgmp_proto::PROTOCOL_VERSION`: the messages and their meaning.
    pub protocol_version: u16,
    /// `codec::FRAME_VERSION`: the bridges' frames.
    pub frame_version: u16,
    /// The bridge's crate version.
    pub bridge_version: String,
}

impl Versions {
    /// This build's.
    pub fn here() -> Versions {
        Versions {
            protocol_version: PROTOCOL_VERSION,
            frame_version: FRAME_VERSION,
            bridge_version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

impl std::fmt::Display for Versions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "protocol {}, bridge frames {}, hgmp-bridge {}",
            self.protocol_version, self.frame_version, self.bridge_version
        )
    }
}

/// Why the world's host's reply is of another build.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Mismatch {
    #[error(
        "the world's host runs another build of hgmp ({there}; this host: {here}): {}",
        USE_ONE_BUILD
    )]
    Differ { here: Versions, there: Versions },
    #[error(
        "the world's host runs an older build of hgmp, which says no versions in its mission reply (this host: {here}): {}",
        USE_ONE_BUILD
    )]
    Missing { here: Versions },
    #[error(
        "the world's host's versions cannot be read ({why}; this host: {here}): {}",
        USE_ONE_BUILD
    )]
    Garbage { here: Versions, why: String },
}

/// The reply's text: the mission file's JSON text (`file_json`, an object) with this build's
/// versions added as its last fields, the file's own bytes unchanged.
pub(crate) fn reply(file_json: &str) -> String {
    let v = Versions::here();
    let fields = format!(
        "\"protocol_version\":{},\"frame_version\":{},\"bridge_version\":{}",
        v.protocol_version,
        v.frame_version,
        serde_json::Value::String(v.bridge_version)
    );
    let body = file_json.trim_end().strip_suffix('}').unwrap_or(file_json);
    if body.trim_end().ends_with('{') {
        format!("{body}{fields}}}")
    } else {
        format!("{body},{fields}}}")
    }
}

/// Whether a reply's versions are this build's.
pub(crate) fn check(reply: &[u8]) -> Result<(), Mismatch> {
    let here = Versions::here();
    let garbage = |why: String| Mismatch::Garbage {
        here: here.clone(),
        why,
    };
    let said: serde_json::Value =
        serde_json::from_slice(reply).map_err(|e| garbage(e.to_string()))?;
    let Some(said) = said.as_object() else {
        return Err(garbage("the reply is not a JSON object".into()));
    };
    let names = ["protocol_version", "frame_version", "bridge_version"];
    if names.iter().all(|n| !said.contains_key(*n)) {
        return Err(Mismatch::Missing { here });
    }
    let number = |name: &str| {
        let v = said.get(name);
        v.and_then(serde_json::Value::as_u64)
            .and_then(|n| u16::try_from(n).ok())
            .ok_or_else(|| garbage(format!("{name} {}", shown(v))))
    };
    let protocol_version = number(names[0])?;
    let frame_version = number(names[1])?;
    let bridge_version = match said.get(names[2]) {
        Some(serde_json::Value::String(s)) if !s.is_empty() && s.len() <= MAX_VERSION_TEXT => {
            s.clone()
        }
        other => return Err(garbage(format!("bridge_version {}", shown(other)))),
    };
    let there = Versions {
        protocol_version,
        frame_version,
        bridge_version,
    };
    if there != here {
        return Err(Mismatch::Differ { here, there });
    }
    Ok(())
}

/// A field as it came, shortened (none: "missing").
fn shown(v: Option<&serde_json::Value>) -> String {
    let Some(v) = v else {
        return "missing".into();
    };
    let text = v.to_string();
    match text.char_indices().nth(MAX_VERSION_TEXT) {
        Some((i, _)) => format!("{}...", &text[..i]),
        None => text,
    }
}

/// The remote slots whose frames were of another build, named once each: the world's host's
/// gate refuses such frames one by one; this says why, once per slot.
#[derive(Debug)]
pub(crate) struct OtherBuilds {
    /// By slot (and one more for keys with no slot of the mission): named already.
    named: Vec<bool>,
}

impl OtherBuilds {
    /// For a mission of `slots` agents.
    pub(crate) fn new(slots: usize) -> OtherBuilds {
        OtherBuilds {
            named: vec![false; slots + 1],
        }
    }

    /// A frame on the `up` key of `slot`: the protocol version it says, if it is another
    /// build's and the first such frame of that slot.
    pub(crate) fn first_of_other_build(
        &mut self,
        slot: Option<usize>,
        bytes: &[u8],
    ) -> Option<u16> {
        let got = crate::codec::header_version(bytes)?;
        if got == PROTOCOL_VERSION {
            return None;
        }
        let stray = self.named.len() - 1;
        let i = slot.filter(|s| *s < stray).unwrap_or(stray);
        let first = !self.named[i];
        self.named[i] = true;
        first.then_some(got)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reply_with(fields: &str) -> Vec<u8> {
        format!("{{\"name\":\"m\"{fields}}}").into_bytes()
    }

    #[test]
    fn the_same_versions_pass() {
        let file = "{\"name\":\"m\",\"world_pid\":1}";
        let text = reply(file);
        // The file's own bytes first (but its closing brace), then the versions.
        let (head, _) = file.split_at(file.len() - 1);
        assert!(text.starts_with(head), "{text}");
        assert!(
            text[head.len()..].starts_with(",\"protocol_version\":"),
            "{text}"
        );
        assert_eq!(check(text.as_bytes()), Ok(()));
        assert_eq!(check(reply("{}").as_bytes()), Ok(()));
    }

    #[test]
    fn other_versions_are_refused_naming_both_sides() {
        let here = Versions::here();
        let other = |p: u16, f: u16, b: &str| {
            reply_with(&format!(
                ",\"protocol_version\":{p},\"frame_version\":{f},\"bridge_version\":\"{b}\""
            ))
        };
        let (p, f, b) = (
            here.protocol_version,
            here.frame_version,
            &here.bridge_version,
        );
        for bytes in [
            other(p - 1, f, b),
            other(p, f + 1, b),
            other(p, f, "0.0.1-old"),
        ] {
            let e = check(&bytes).unwrap_err();
            assert!(matches!(e, Mismatch::Differ { .. }), "{e:?}");
            let text = e.to_string();
            assert!(text.contains(&here.to_string()), "{text}");
            assert!(text.contains("another build"), "{text}");
            assert!(text.contains(USE_ONE_BUILD), "{text}");
        }
        let e = check(&other(p + 7, f, b)).unwrap_err().to_string();
        assert!(e.contains(&format!("protocol {}, ", p + 7)), "{e}");
        assert!(e.contains(&format!("this host: protocol {p}, ")), "{e}");
    }

    #[test]
    fn a_reply_without_versions_is_an_older_build() {
        let e = check(&reply_with(",\"world_pid\":1")).unwrap_err();
        assert_eq!(
            e,
            Mismatch::Missing {
                here: Versions::here()
            }
        );
        let text = e.to_string();
        assert!(text.contains("older build"), "{text}");
        assert!(text.contains(&Versions::here().to_string()), "{text}");
        assert!(text.contains(USE_ONE_BUILD), "{text}");
    }

    #[test]
    fn garbage_versions_are_refused_with_what_was_wrong() {
        for (fields, word) in [
            (
                ",\"protocol_version\":\"six\",\"frame_version\":1,\"bridge_version\":\"x\"",
                "protocol_version \"six\"",
            ),
            (
                ",\"protocol_version\":70000,\"frame_version\":1",
                "protocol_version 70000",
            ),
            (",\"protocol_version\":-1", "protocol_version -1"),
            (",\"frame_version\":1", "protocol_version missing"),
            (
                ",\"protocol_version\":6,\"frame_version\":1,\"bridge_version\":7",
                "bridge_version 7",
            ),
            (
                ",\"protocol_version\":6,\"frame_version\":1,\"bridge_version\":\"\"",
                "bridge_version \"\"",
            ),
        ] {
            let e = check(&reply_with(fields)).unwrap_err();
            assert!(matches!(e, Mismatch::Garbage { .. }), "{fields}: {e:?}");
            let text = e.to_string();
            assert!(text.contains(word), "{fields}: {text}");
            assert!(text.contains(USE_ONE_BUILD), "{text}");
        }
        let long = format!(
            ",\"protocol_version\":6,\"frame_version\":1,\"bridge_version\":\"{}\"",
            "9".repeat(10_000)
        );
        let text = check(&reply_with(&long)).unwrap_err().to_string();
        assert!(text.len() < 400, "{text}");
        for bytes in [&b"["[..], b"[1]", b"", b"\xff"] {
            assert!(matches!(check(bytes), Err(Mismatch::Garbage { .. })));
        }
    }

    #[test]
    fn frames_of_another_build_are_named_once_per_slot() {
        use crate::codec::Frame;
        use hgmp_proto::agent_to_world::ToWorld;
        use hgmp_proto::header::Header;
        let frame = |version: u16| {
            let mut h = Header::new(1, 2, 0, 0);
            h.version = version;
            Frame::Up(Box::new(ToWorld::new(h))).to_bytes()
        };
        let old = frame(PROTOCOL_VERSION - 1);
        let mut seen = OtherBuilds::new(3);
        assert_eq!(
            seen.first_of_other_build(Some(0), &frame(PROTOCOL_VERSION)),
            None
        );
        assert_eq!(
            seen.first_of_other_build(Some(0), &old),
            Some(PROTOCOL_VERSION - 1)
        );
        assert_eq!(seen.first_of_other_build(Some(0), &old), None);
        assert_eq!(
            seen.first_of_other_build(Some(2), &old),
            Some(PROTOCOL_VERSION - 1)
        );
        // Keys of no slot of the mission share one name, however many there are.
        assert!(seen.first_of_other_build(Some(3), &old).is_some());
        assert_eq!(seen.first_of_other_build(Some(1 << 40), &old), None);
        assert_eq!(seen.first_of_other_build(None, &old), None);
        // A frame with no header to read says nothing.
        assert_eq!(seen.first_of_other_build(Some(1), &[99, 1, 2]), None);
        assert!(seen.first_of_other_build(Some(1), &old).is_some());
    }
}
