//! Mission recordings: a versioned header (format and protocol versions, the full
//! configuration, the seed) and one frame per tick (positions, holds, the board, agreements,
//! gathered and spawned tasks, faults, the world's digest), streamed as length-prefixed,
//! checksummed postcard records and flushed per tick; the reader that checks all of it; a
//! replay that re-simulates the mission and compares every tick; and pictures of it (animated
//! GIF, PNG). docs/recording.md describes the bytes.
//!
//! It does not run missions over a transport (the engine and the runtime do; they call
//! [`capture::frame`] from their `on_tick`), and it has no clock: same recording, same output.
#![forbid(unsafe_code)]

pub mod capture;
mod compare;
mod crc;
pub mod draw;
pub mod error;
pub mod events;
pub mod faults_out;
pub mod format;
pub mod params;
pub mod reader;
pub mod replay;
pub mod writer;

pub use crc::crc32;
pub use error::RecordError;
pub use format::{End, FORMAT_VERSION, Frame, Header, MAGIC};
pub use reader::Recording;
pub use writer::Writer;

/// The bytes of one frame as the live view receives them (postcard, like a record's payload).
pub fn encode_frame(frame: &Frame) -> Vec<u8> {
    postcard::to_allocvec(frame).expect("a frame always encodes")
}

/// A frame from the live view's bytes.
pub fn decode_frame(bytes: &[u8]) -> Result<Frame, RecordError> {
    postcard::from_bytes(bytes).map_err(|e| RecordError::Corrupt {
        record: 0,
        offset: 0,
        what: format!("a live frame cannot be decoded: {e}"),
    })
}
