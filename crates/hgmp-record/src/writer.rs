//! Writing a recording as the mission runs: the magic, the format version, the header, then one
//! record per tick, each flushed at once, so that a mission killed at any moment leaves a file
//! that reads up to its last complete tick.

use crate::crc::crc32;
use crate::error::RecordError;
use crate::format::{End, FORMAT_VERSION, Frame, Header, MAGIC};
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// `format::Record` by reference: the same bytes without a copy of the frame.
#[derive(Serialize)]
enum RecordRef<'a> {
    Frame(&'a Frame),
    End(&'a End),
}

/// A recording being written to `W`.
pub struct Writer<W: Write> {
    out: W,
    scratch: Vec<u8>,
}

impl Writer<BufWriter<File>> {
    /// Create (or truncate) the file at `path` and write the header.
    pub fn create(path: &Path, header: &Header) -> Result<Self, RecordError> {
        let file = File::create(path)
            .map_err(|e| RecordError::io(format!("creating {}", path.display()), e))?;
        Writer::new(BufWriter::new(file), header)
    }
}

impl<W: Write> Writer<W> {
    /// Start a recording on `out`: magic, version, header (flushed).
    pub fn new(mut out: W, header: &Header) -> Result<Self, RecordError> {
        out.write_all(&MAGIC)
            .and_then(|_| out.write_all(&FORMAT_VERSION.to_le_bytes()))
            .map_err(|e| RecordError::io("writing the recording", e))?;
        let mut w = Writer {
            out,
            scratch: Vec::new(),
        };
        w.record(header)?;
        Ok(w)
    }

    /// Append one tick's frame and flush it to the operating system.
    pub fn frame(&mut self, frame: &Frame) -> Result<(), RecordError> {
        self.record(&RecordRef::Frame(frame))
    }

    /// Append the end record (the mission's report) and hand back the output.
    pub fn end(mut self, end: &End) -> Result<W, RecordError> {
        self.record(&RecordRef::End(end))?;
        Ok(self.out)
    }

    fn record(&mut self, value: &impl Serialize) -> Result<(), RecordError> {
        self.scratch.clear();
        let bytes = encode(value)?;
        self.scratch
            .extend_from_slice(&(bytes.len() as u32).to_le_bytes());
        self.scratch.extend_from_slice(&crc32(&bytes).to_le_bytes());
        self.scratch.extend_from_slice(&bytes);
        self.out
            .write_all(&self.scratch)
            .and_then(|_| self.out.flush())
            .map_err(|e| RecordError::io("writing the recording", e))
    }
}

fn encode(value: &impl Serialize) -> Result<Vec<u8>, RecordError> {
    postcard::to_allocvec(value).map_err(|e| RecordError::Corrupt {
        record: 0,
        offset: 0,
        what: format!("cannot encode: {e}"),
    })
}
