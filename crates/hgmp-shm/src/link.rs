//! What a bridge process (`hgmp-bridge`) tells the process that started it, on its standard
//! output: that it is up (its Zenoh session is open), why it failed, and for a watcher of a
//! mission on another host the mission file, the live frames and the world's end. Each record
//! is a tag byte, a little-endian `u32` length and that many bytes; a reader refuses what cannot
//! be a record (an unknown tag, a length over [`MAX`], text that is not UTF-8) with an error,
//! never a panic. The other way, the parent says one thing: closing the bridge's standard input
//! asks it to finish.

use crate::error::ShmError;
use std::io::{Read, Write};

/// The longest record a reader takes (a live frame of the largest mission is far shorter).
pub const MAX: usize = 64 << 20;

/// One record from a bridge process.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BridgeSays {
    /// The bridge's session is open: its parent may go on.
    Up,
    /// The bridge failed: bad input (`input`: exit code 2) or a failure of the run (1).
    Failed { input: bool, why: String },
    /// A watcher's mission file, as the world's host sent it (JSON).
    Mission(String),
    /// A live frame: when the world's host sent it (nanoseconds since the Unix epoch) and its
    /// bytes (an empty frame: the mission is over).
    Frame { sent_ns: u64, frame: Vec<u8> },
    /// The world's liveliness token went: the mission is over or out of reach for good.
    WorldGone,
}

const UP: u8 = b'U';
const FAILED_INPUT: u8 = b'I';
const FAILED_RUN: u8 = b'R';
const MISSION: u8 = b'M';
const FRAME: u8 = b'F';
const WORLD_GONE: u8 = b'W';

impl BridgeSays {
    /// Write the record to `w` and flush it.
    pub fn write_to(&self, w: &mut impl Write) -> std::io::Result<()> {
        let (tag, body): (u8, Vec<u8>) = match self {
            BridgeSays::Up => (UP, Vec::new()),
            BridgeSays::Failed { input, why } => {
                let tag = if *input { FAILED_INPUT } else { FAILED_RUN };
                (tag, why.as_bytes().to_vec())
            }
            BridgeSays::Mission(text) => (MISSION, text.as_bytes().to_vec()),
            BridgeSays::Frame { sent_ns, frame } => {
                let mut b = Vec::with_capacity(8 + frame.len());
                b.extend_from_slice(&sent_ns.to_le_bytes());
                b.extend_from_slice(frame);
                (FRAME, b)
            }
            BridgeSays::WorldGone => (WORLD_GONE, Vec::new()),
        };
        let len = u32::try_from(body.len())
            .ok()
            .filter(|&n| n as usize <= MAX)
            .ok_or_else(|| std::io::Error::other("a record longer than the pipe takes"))?;
        w.write_all(&[tag])?;
        w.write_all(&len.to_le_bytes())?;
        w.write_all(&body)?;
        w.flush()
    }

    /// The next record of `r`; `None` when it ends between records (the bridge exited).
    pub fn read_from(r: &mut impl Read) -> Result<Option<BridgeSays>, ShmError> {
        let bad = |why: &str| ShmError::BridgeLink(why.into());
        let mut head = [0u8; 5];
        match read_full(r, &mut head)? {
            0 => return Ok(None),
            5 => {}
            _ => return Err(bad("it ended inside a record")),
        }
        let len = u32::from_le_bytes([head[1], head[2], head[3], head[4]]) as usize;
        if len > MAX {
            return Err(bad(&format!("a record of {len} bytes (at most {MAX})")));
        }
        let mut body = vec![0u8; len];
        if read_full(r, &mut body)? != len {
            return Err(bad("it ended inside a record"));
        }
        let text = |b: Vec<u8>| String::from_utf8(b).map_err(|_| bad("text that is not UTF-8"));
        let empty = |b: &[u8], what: BridgeSays| match b.is_empty() {
            true => Ok(what),
            false => Err(bad("a record that carries nothing, with bytes")),
        };
        Ok(Some(match head[0] {
            UP => empty(&body, BridgeSays::Up)?,
            WORLD_GONE => empty(&body, BridgeSays::WorldGone)?,
            FAILED_INPUT | FAILED_RUN => BridgeSays::Failed {
                input: head[0] == FAILED_INPUT,
                why: text(body)?,
            },
            MISSION => BridgeSays::Mission(text(body)?),
            FRAME => {
                let Some((stamp, frame)) = body.split_first_chunk::<8>() else {
                    return Err(bad("a frame without its send time"));
                };
                BridgeSays::Frame {
                    sent_ns: u64::from_le_bytes(*stamp),
                    frame: frame.to_vec(),
                }
            }
            t => return Err(bad(&format!("an unknown record tag {t:#04x}"))),
        }))
    }
}

/// Fill `buf` from `r` as far as it goes; the bytes read (short only at the end of `r`).
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> Result<usize, ShmError> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(ShmError::io("reading the bridge process's output", e)),
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_record_reads_back_as_written_and_the_end_is_none() {
        let all = [
            BridgeSays::Up,
            BridgeSays::Failed {
                input: true,
                why: "zenoh: bad endpoint".into(),
            },
            BridgeSays::Failed {
                input: false,
                why: String::new(),
            },
            BridgeSays::Mission("{\"name\":\"m\"}".into()),
            BridgeSays::Frame {
                sent_ns: 1 << 40,
                frame: vec![1, 2, 3],
            },
            BridgeSays::Frame {
                sent_ns: 0,
                frame: vec![],
            },
            BridgeSays::WorldGone,
        ];
        let mut bytes = Vec::new();
        for r in &all {
            r.write_to(&mut bytes).unwrap();
        }
        let mut rd = bytes.as_slice();
        for r in &all {
            assert_eq!(BridgeSays::read_from(&mut rd).unwrap().as_ref(), Some(r));
        }
        assert_eq!(BridgeSays::read_from(&mut rd).unwrap(), None);
    }

    #[test]
    fn what_cannot_be_a_record_is_an_error_naming_why() {
        let err = |b: &[u8]| BridgeSays::read_from(&mut &b[..]).unwrap_err().to_string();
        assert!(err(b"U\x00").contains("inside a record"));
        assert!(err(b"M\x05\x00\x00\x00ab").contains("inside a record"));
        assert!(err(b"X\x00\x00\x00\x00").contains("unknown record tag 0x58"));
        assert!(err(b"M\xff\xff\xff\xff").contains("at most"));
        assert!(err(b"M\x02\x00\x00\x00\xff\xfe").contains("UTF-8"));
        assert!(err(b"F\x03\x00\x00\x00abc").contains("send time"));
        assert!(err(b"U\x01\x00\x00\x00a").contains("carries nothing"));
    }
}
