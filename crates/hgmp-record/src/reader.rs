//! Reading a recording back. Every record is checked (length, CRC-32, postcard decoding, tick
//! order, every index against the header) before anyone uses it: a corrupt file is an error that
//! says where, never a panic. A file that simply stops (the mission was killed while it was being
//! written) reads up to its last complete frame, and says that it was cut short.

use crate::crc::crc32;
use crate::error::RecordError;
use crate::format::{
    AgentRef, End, FORMAT_VERSION, Frame, Header, MAGIC, OLDEST_FORMAT, Record, RecordV2, RoleRec,
    TaskStateRec,
};
use crate::params::{self, take};
use hgmp_model::params::Params;
use std::path::Path;

/// The largest record a reader accepts (a frame of 2048 agents and a full 4096 x 4096 board is
/// far below it); a larger length field is corruption.
pub const MAX_RECORD: u32 = 64 << 20;

/// A recording as read.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub header: Header,
    /// The header's configuration, checked.
    pub params: Params,
    /// One per tick, ticks 0, 1, 2, ... in order.
    pub frames: Vec<Frame>,
    /// The end record, if the mission ran to its end.
    pub end: Option<End>,
    /// Why the recording stops early, if it does: it ends inside a record, or without the end
    /// record (the mission was killed).
    pub cut_short: Option<String>,
}

impl Recording {
    /// Read the recording in `path`: a regular file of at most 4 GiB
    /// (`hgmp_config::files::RECORDING`), its size checked before it is read.
    pub fn read_file(path: &Path) -> Result<Recording, RecordError> {
        let bytes = hgmp_config::files::read_limited(path, hgmp_config::files::RECORDING)
            .map_err(|e| RecordError::io(format!("reading {}", path.display()), e))?;
        Recording::read(&bytes)
    }

    /// Read a recording from its bytes.
    pub fn read(bytes: &[u8]) -> Result<Recording, RecordError> {
        if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
            return Err(RecordError::NotARecording);
        }
        let Some(v) = bytes.get(8..12) else {
            return Err(RecordError::NoHeader {
                offset: bytes.len() as u64,
            });
        };
        let version = u32::from_le_bytes([v[0], v[1], v[2], v[3]]);
        if !(OLDEST_FORMAT..=FORMAT_VERSION).contains(&version) {
            return Err(RecordError::Version {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let mut r = Records {
            bytes,
            pos: 12,
            n: 0,
        };
        let header = match r.next() {
            Next::Record(offset, payload) => header(payload, version, offset)?,
            Next::Eof | Next::Partial(_) => {
                return Err(RecordError::NoHeader {
                    offset: bytes.len() as u64,
                });
            }
            Next::Corrupt(e) => return Err(e),
        };
        let params = header.params.clone();
        let shape = Shape::new(&params, &header)?;
        let mut frames: Vec<Frame> = Vec::new();
        let mut end = None;
        let mut cut_short = None;
        loop {
            match r.next() {
                Next::Record(offset, payload) => {
                    let record = r.n - 1;
                    if end.is_some() {
                        return Err(corrupt(record, offset, "data after the end record".into()));
                    }
                    let decoded = decode_record(payload, version, record, offset)?;
                    take_record(
                        decoded,
                        (record, offset),
                        &params,
                        &shape,
                        &mut frames,
                        &mut end,
                    )?;
                }
                Next::Eof => {
                    if end.is_none() {
                        cut_short = Some(format!(
                            "the recording stops after {} ticks without its end record (the \
                             mission did not finish)",
                            frames.len()
                        ));
                    }
                    break;
                }
                Next::Partial(what) => {
                    cut_short = Some(format!(
                        "the recording stops after {} complete ticks: {what}",
                        frames.len()
                    ));
                    break;
                }
                Next::Corrupt(e) => return Err(e),
            }
        }
        Ok(Recording {
            header,
            params,
            frames,
            end,
            cut_short,
        })
    }
}

/// Take one decoded record after the header: a frame in its place (checked against the
/// header's shape), or the end record (its tick count checked); at (record number, offset).
fn take_record(
    decoded: Record,
    (record, offset): (u64, u64),
    params: &Params,
    shape: &Shape,
    frames: &mut Vec<Frame>,
    end: &mut Option<End>,
) -> Result<(), RecordError> {
    match decoded {
        Record::Frame(f) => {
            let want = frames.len() as u32;
            if want >= params.iterations {
                return Err(corrupt(
                    record,
                    offset,
                    format!("a frame beyond the mission's {} ticks", params.iterations),
                ));
            }
            shape
                .check(&f, want)
                .map_err(|what| corrupt(record, offset, what))?;
            frames.push(f);
        }
        Record::End(e) => {
            // A perpetual mission runs all its ticks; another may end
            // early, when every task is gathered.
            let short = params.perpetual && e.ticks != params.iterations;
            if e.ticks != frames.len() as u32 || short {
                return Err(corrupt(
                    record,
                    offset,
                    format!(
                        "the end record says {} ticks, the recording has {} \
                             of the mission's {}",
                        e.ticks,
                        frames.len(),
                        params.iterations
                    ),
                ));
            }
            *end = Some(e);
        }
    }
    Ok(())
}

fn corrupt(record: u64, offset: u64, what: String) -> RecordError {
    RecordError::Corrupt {
        record,
        offset,
        what,
    }
}

/// The header of a file of format `version`, its parameters checked.
fn header(payload: &[u8], version: u32, offset: u64) -> Result<Header, RecordError> {
    let bad = |e: postcard::Error| corrupt(0, offset, format!("cannot decode: {e}"));
    let mut b = payload;
    let format_version: u32 = take(&mut b).map_err(bad)?;
    if format_version != version {
        return Err(corrupt(
            0,
            offset,
            format!("the header says format version {format_version}, the file {version}"),
        ));
    }
    let protocol_version: u16 = take(&mut b).map_err(bad)?;
    let hgmp_version: String = take(&mut b).map_err(bad)?;
    let seed: u64 = take(&mut b).map_err(bad)?;
    let transport: String = take(&mut b).map_err(bad)?;
    let params = params::decode(&mut b, version).map_err(bad)?;
    let agents: Vec<AgentRef> = take(&mut b).map_err(bad)?;
    if !b.is_empty() {
        return Err(corrupt(
            0,
            offset,
            format!("{} bytes left over after decoding", b.len()),
        ));
    }
    Ok(Header {
        format_version,
        protocol_version,
        hgmp_version,
        seed,
        transport,
        params: params.into_params()?,
        agents,
    })
}

/// A record after the header, of format `version` (a frame of format 2 or 3 has no events).
fn decode_record(
    payload: &[u8],
    version: u32,
    record: u64,
    offset: u64,
) -> Result<Record, RecordError> {
    if version >= 4 {
        return decode::<Record>(payload, record, offset);
    }
    Ok(match decode::<RecordV2>(payload, record, offset)? {
        RecordV2::Frame(f) => Record::Frame(f.into()),
        RecordV2::End(e) => Record::End(e),
    })
}

fn decode<T: serde::de::DeserializeOwned>(
    payload: &[u8],
    record: u64,
    offset: u64,
) -> Result<T, RecordError> {
    match postcard::take_from_bytes::<T>(payload) {
        Ok((v, [])) => Ok(v),
        Ok((_, rest)) => Err(corrupt(
            record,
            offset,
            format!("{} bytes left over after decoding", rest.len()),
        )),
        Err(e) => Err(corrupt(record, offset, format!("cannot decode: {e}"))),
    }
}

/// The records of a file: `[length u32 LE][crc32 u32 LE][payload]`.
struct Records<'a> {
    bytes: &'a [u8],
    pos: usize,
    n: u64,
}

enum Next<'a> {
    Record(u64, &'a [u8]),
    Eof,
    /// The file ends inside a record.
    Partial(String),
    Corrupt(RecordError),
}

impl<'a> Records<'a> {
    fn next(&mut self) -> Next<'a> {
        let rest = &self.bytes[self.pos..];
        let offset = self.pos as u64;
        if rest.is_empty() {
            return Next::Eof;
        }
        if rest.len() < 8 {
            return Next::Partial(format!(
                "record {} at byte {offset} has {} of its 8 header bytes",
                self.n,
                rest.len()
            ));
        }
        let len = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]);
        let crc = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]);
        if len > MAX_RECORD {
            return Next::Corrupt(corrupt(
                self.n,
                offset,
                format!("length {len} is above the limit of {MAX_RECORD} bytes"),
            ));
        }
        let Some(payload) = rest.get(8..8 + len as usize) else {
            return Next::Partial(format!(
                "record {} at byte {offset} has {} of its {len} bytes",
                self.n,
                rest.len() - 8
            ));
        };
        if crc32(payload) != crc {
            return Next::Corrupt(corrupt(
                self.n,
                offset,
                format!(
                    "checksum mismatch (stored {crc:08x}, computed {:08x})",
                    crc32(payload)
                ),
            ));
        }
        self.pos += 8 + len as usize;
        self.n += 1;
        Next::Record(offset, payload)
    }
}

/// What every frame must fit: the header's agents and grid.
struct Shape {
    agents: Vec<hgmp_model::messages::AgentId>,
    roles: Vec<RoleRec>,
    hunters: u32,
    tiles: u32,
}

impl Shape {
    fn new(p: &Params, header: &Header) -> Result<Shape, RecordError> {
        let agents: Vec<hgmp_model::messages::AgentId> = hgmp_model::world::World::new(p)
            .map_err(|e| RecordError::BadParams(e.to_string()))?
            .agents()
            .collect();
        let expected: Vec<AgentRef> = agents.iter().copied().map(AgentRef::from).collect();
        if expected != header.agents {
            return Err(RecordError::BadParams(format!(
                "the header lists {} agents, the configuration makes {}",
                header.agents.len(),
                expected.len()
            )));
        }
        Ok(Shape {
            agents,
            roles: header.agents.iter().map(|a| a.role).collect(),
            hunters: p.hunters,
            tiles: p.grid_width * p.grid_height,
        })
    }

    fn check(&self, f: &Frame, tick: u32) -> Result<(), String> {
        if f.tick != tick {
            return Err(format!(
                "frame of tick {} where tick {tick} was due",
                f.tick
            ));
        }
        let t = f.tick;
        if f.agents.len() != self.roles.len() {
            return Err(format!(
                "tick {t}: {} agents, the header has {}",
                f.agents.len(),
                self.roles.len()
            ));
        }
        let tile = |what: &str, v: u32| {
            if v < self.tiles {
                Ok(())
            } else {
                Err(format!("tick {t}: {what} on tile {v}, outside the grid"))
            }
        };
        let slot = |what: &str, v: u32| {
            if (v as usize) < self.roles.len() {
                Ok(())
            } else {
                Err(format!(
                    "tick {t}: {what} names agent slot {v}, which does not exist"
                ))
            }
        };
        let hunter = |what: &str, v: u32| {
            if v < self.hunters {
                Ok(())
            } else {
                Err(format!(
                    "tick {t}: {what} names hunter {v}, which does not exist"
                ))
            }
        };
        let finite = |what: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("tick {t}: {what} is {v}"))
            }
        };
        for a in &f.agents {
            tile("an agent", a.tile)?;
            finite("a distance", a.distance)?;
            finite("a cost", a.cost)?;
        }
        for x in &f.tasks {
            tile("a task", x.tile)?;
            match x.state {
                TaskStateRec::Hidden => {}
                TaskStateRec::Held(h) => hunter("a held task", h)?,
                TaskStateRec::Assigned(s) => slot("an assigned task", s)?,
            }
        }
        for b in &f.board {
            hunter("the board", b.hunter)?;
            tile("a board entry", b.tile)?;
        }
        for a in &f.agreements {
            hunter("an agreement", a.hunter)?;
            let g = self
                .roles
                .iter()
                .filter(|r| **r == RoleRec::Gatherer)
                .count();
            if a.gatherer as usize >= g {
                return Err(format!(
                    "tick {t}: an agreement names gatherer {}, which does not exist",
                    a.gatherer
                ));
            }
        }
        for d in &f.drops {
            hunter("a drop", d.hunter)?;
        }
        for &(s, _) in &f.gathered {
            slot("a gathered task", s)?;
        }
        for &(_, tl) in &f.spawned {
            tile("a spawned task", tl)?;
        }
        for &s in &f.lost {
            slot("a lost agent", s)?;
        }
        let agent = |s: u32| self.agents.get(s as usize).copied();
        for e in &f.events {
            crate::events::event(e, t, agent)
                .map_err(|what| format!("tick {t}: an event: {what}"))?;
        }
        Ok(())
    }
}
