//! The header's configuration to and from the model's `Params`, key by key in the order of
//! `hgmp_config::recorded_keys`: the writer writes every key of [`FORMAT_VERSION`], the reader
//! the keys of the file's version (a key added since takes its default, the paper's value).
//! Reading checks every value against the limits the config reader applies, so that a corrupted
//! header is an error here and never a panic (or a huge allocation) in the model.

use crate::error::RecordError;
use crate::format::{AgentRef, FORMAT_VERSION, ObstaclesRec, RoleRec};
use hgmp_config::{Encoding, Recorded, RecordedKey, recorded_keys};
use hgmp_model::limits;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::{Obstacles, Params};
use serde::Serializer;
use serde::de::DeserializeOwned;
use serde::ser::{Error as _, SerializeTuple};

/// `Header::params` as written: each recorded key's value, one after the other.
pub(crate) fn encode<S: Serializer>(p: &Params, s: S) -> Result<S::Ok, S::Error> {
    let keys = recorded_keys(FORMAT_VERSION);
    let mut t = s.serialize_tuple(keys.len())?;
    for k in &keys {
        match k.get(p).map_err(S::Error::custom)? {
            Recorded::Byte(v) => t.serialize_element(&v)?,
            Recorded::Uint(v) => t.serialize_element(&v)?,
            Recorded::Uint64(v) => t.serialize_element(&v)?,
            Recorded::Real(v) => t.serialize_element(&v)?,
            Recorded::Flag(v) => t.serialize_element(&v)?,
            Recorded::MaybeReal(v) => t.serialize_element(&v)?,
            Recorded::Obstacles(o) => t.serialize_element(&obstacles_rec(&o))?,
            Recorded::Text(v) => t.serialize_element(&v)?,
        }
    }
    t.end()
}

/// The line before the generated list of recorded parameters in docs/recording.md.
pub const LAYOUT_START: &str = "<!-- recorded parameters: generated from crates/hgmp-config/src/table.rs; do not edit by hand -->";
/// The line after it.
pub const LAYOUT_END: &str = "<!-- end of the recorded parameters -->";

/// The header's parameters as written by this format, as a Markdown table for
/// docs/recording.md: position, key, the format that added it, the encoding.
pub fn params_layout() -> String {
    let mut out = format!(
        "In format {FORMAT_VERSION}:\n\n| # | key | since | written as |\n|---|---|---|---|\n"
    );
    for k in recorded_keys(FORMAT_VERSION) {
        let s = k.slot();
        out.push_str(&format!(
            "| {} | `{}` | {} | {} |\n",
            s.index,
            k.name(),
            s.since,
            k.describe()
        ));
    }
    out
}

fn obstacles_rec(o: &Obstacles) -> ObstaclesRec {
    match o {
        Obstacles::None => ObstaclesRec::None,
        Obstacles::Random { density } => ObstaclesRec::Random { density: *density },
        Obstacles::Map { name, blocked } => ObstaclesRec::Map {
            name: name.clone(),
            blocked: pack_bits(blocked),
        },
    }
}

/// The next postcard value of `bytes`.
pub(crate) fn take<T: DeserializeOwned>(bytes: &mut &[u8]) -> Result<T, postcard::Error> {
    let (v, rest) = postcard::take_from_bytes(bytes)?;
    *bytes = rest;
    Ok(v)
}

/// A recorded value as decoded: the obstacles still packed, until the grid's size is checked.
enum Value {
    Plain(Recorded),
    Obstacles(ObstaclesRec),
}

/// The header's parameters as decoded, not yet checked.
pub(crate) struct Decoded(Vec<(RecordedKey, Value)>);

/// Decode the parameters of a recording of format `version` from the front of `bytes`.
pub(crate) fn decode(bytes: &mut &[u8], version: u32) -> Result<Decoded, postcard::Error> {
    let mut out = Vec::new();
    for k in recorded_keys(version) {
        let v = match k.encoding() {
            Encoding::Byte => Value::Plain(Recorded::Byte(take(bytes)?)),
            Encoding::Uint => Value::Plain(Recorded::Uint(take(bytes)?)),
            Encoding::Uint64 => Value::Plain(Recorded::Uint64(take(bytes)?)),
            Encoding::Real => Value::Plain(Recorded::Real(take(bytes)?)),
            Encoding::Flag => Value::Plain(Recorded::Flag(take(bytes)?)),
            Encoding::MaybeReal => Value::Plain(Recorded::MaybeReal(take(bytes)?)),
            Encoding::Obstacles => Value::Obstacles(take(bytes)?),
            Encoding::Text => Value::Plain(Recorded::Text(take(bytes)?)),
        };
        out.push((k, v));
    }
    Ok(Decoded(out))
}

fn pack_bits(bits: &[bool]) -> Vec<u8> {
    let mut out = vec![0u8; bits.len().div_ceil(8)];
    for (i, _) in bits.iter().enumerate().filter(|(_, b)| **b) {
        out[i / 8] |= 1 << (i % 8);
    }
    out
}

fn unpack_bits(bytes: &[u8], n: usize) -> Vec<bool> {
    (0..n).map(|i| bytes[i / 8] & (1 << (i % 8)) != 0).collect()
}

fn bad(key: &str, value: impl std::fmt::Display, allowed: &str) -> RecordError {
    RecordError::BadParams(format!("{key} = {value}, allowed {allowed}"))
}

/// The map's tiles of a grid of `p`'s size, checked before they are unpacked.
fn obstacles(rec: ObstaclesRec, p: &Params) -> Result<Obstacles, RecordError> {
    let side = |key, v: u32| {
        let (lo, hi) = limits::GRID_SIDE;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(bad(key, v, &format!("{lo}..={hi}")))
        }
    };
    let w = side("grid.width", p.grid_width)?;
    let h = side("grid.height", p.grid_height)?;
    let n = w as usize * h as usize;
    Ok(match rec {
        ObstaclesRec::None => Obstacles::None,
        ObstaclesRec::Random { density } => Obstacles::Random { density },
        ObstaclesRec::Map { name, blocked } => {
            if blocked.len() != n.div_ceil(8) {
                return Err(bad(
                    "the map's blocked tiles",
                    format!("{} bytes", blocked.len()),
                    &format!("{} bytes for {w}x{h}", n.div_ceil(8)),
                ));
            }
            Obstacles::Map {
                name,
                blocked: unpack_bits(&blocked, n),
            }
        }
    })
}

impl Decoded {
    /// The model's parameters: the choices decoded by the keys, every range judged by
    /// [`Params::check`] (the limits the config reader applies: a recording cannot hold what a
    /// config could not say). The grid's size is checked before the map's tiles are unpacked.
    pub(crate) fn into_params(self) -> Result<Params, RecordError> {
        let mut p = Params::paper();
        let mut packed = Vec::new();
        for (k, v) in self.0 {
            match v {
                Value::Plain(r) => k.set(&mut p, r).map_err(RecordError::BadParams)?,
                Value::Obstacles(rec) => packed.push((k, rec)),
            }
        }
        for (k, rec) in packed {
            let o = obstacles(rec, &p)?;
            k.set(&mut p, Recorded::Obstacles(o))
                .map_err(RecordError::BadParams)?;
        }
        p.check()
            .map_err(|e| RecordError::BadParams(e.to_string()))?;
        if p.agent_count() == 0 {
            return Err(RecordError::BadParams("the mission has no agent".into()));
        }
        Ok(p)
    }
}

impl From<AgentId> for AgentRef {
    fn from(a: AgentId) -> Self {
        AgentRef {
            role: match a.role {
                Role::Hunter => RoleRec::Hunter,
                Role::Gatherer => RoleRec::Gatherer,
                Role::Generalist => RoleRec::Generalist,
            },
            index: a.index,
        }
    }
}

impl From<AgentRef> for AgentId {
    fn from(a: AgentRef) -> Self {
        AgentId {
            role: match a.role {
                RoleRec::Hunter => Role::Hunter,
                RoleRec::Gatherer => Role::Gatherer,
                RoleRec::Generalist => Role::Generalist,
            },
            index: a.index,
        }
    }
}

impl RoleRec {
    pub fn name(self) -> &'static str {
        match self {
            RoleRec::Hunter => "hunter",
            RoleRec::Gatherer => "gatherer",
            RoleRec::Generalist => "generalist",
        }
    }
}

impl std::fmt::Display for AgentRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.role.name(), self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(p: &Params) -> Vec<u8> {
        #[derive(serde::Serialize)]
        struct Only<'a>(#[serde(serialize_with = "encode")] &'a Params);
        postcard::to_allocvec(&Only(p)).unwrap()
    }

    fn read(b: &[u8]) -> Result<Params, RecordError> {
        let mut rest = b;
        let d = decode(&mut rest, FORMAT_VERSION).expect("decodes");
        assert!(rest.is_empty());
        d.into_params()
    }

    fn refused(edit: impl Fn(&mut Params)) -> String {
        let mut p = Params::paper();
        edit(&mut p);
        read(&bytes(&p)).unwrap_err().to_string()
    }

    #[test]
    fn a_header_is_held_to_the_config_readers_limits() {
        assert_eq!(read(&bytes(&Params::paper())).unwrap(), Params::paper());
        // Each refused by the model's one statement of the limits, naming its key.
        type Edit = fn(&mut Params);
        let cases: [(&str, Edit); 5] = [
            ("gatherer.sensing_radius", |p| {
                p.gatherer_sensing_radius = 0.0
            }),
            ("grid.obstacles", |p| {
                p.obstacles = Obstacles::Random { density: 0.9 }
            }),
            ("agents.hunters", |p| p.hunters = 5000),
            ("gatherer.queue", |p| p.gatherer_queue = 11),
            ("grid.width", |p| p.grid_width = 5000),
        ];
        for (key, edit) in cases {
            let e = refused(edit);
            assert!(e.contains(key), "{key}: {e}");
        }
        // A choice beyond its words, and a map whose tiles do not fit the grid.
        let mut b = bytes(&Params::paper());
        b[0] = 7;
        assert_eq!(
            read(&b).unwrap_err().to_string(),
            "the header's configuration is invalid: scheme = 7, allowed 0..=1"
        );
        let mut p = Params::paper();
        p.obstacles = Obstacles::Map {
            name: "m".into(),
            blocked: vec![false; 10],
        };
        assert!(
            read(&bytes(&p))
                .unwrap_err()
                .to_string()
                .contains("the map's blocked tiles")
        );
    }

    /// A key recorded since a version this hgmp does not write would be left out silently.
    #[test]
    fn every_recorded_key_is_written_by_this_format() {
        for k in recorded_keys(u32::MAX) {
            assert!(
                k.slot().since <= FORMAT_VERSION,
                "`{}` is recorded since format {}: raise FORMAT_VERSION to it (docs/recording.md, \
                 \"Versions\")",
                k.name(),
                k.slot().since
            );
        }
        let layout = params_layout();
        assert!(
            layout.contains("| 0 | `scheme` | 2 | u8: 0 \"hunter-gatherer\", 1 \"single-type\" |")
        );
    }

    #[test]
    fn a_map_and_an_imperfect_network_read_back() {
        let mut p = Params::paper();
        let (w, h) = (p.grid_width as usize, p.grid_height as usize);
        p.obstacles = Obstacles::Map {
            name: "maps/x.map".into(),
            blocked: (0..w * h).map(|i| i % 7 == 0 && i > 0).collect(),
        };
        p.comms.range = Some(30.0);
        p.comms.latency_to_hunter = 2;
        p.comms.timeout = 9;
        assert_eq!(read(&bytes(&p)).unwrap(), p);
    }
}
