//! Reading a file the user named, with a limit: only a regular file (a device such as
//! `/dev/zero` never ends, a FIFO blocks whoever opens it, a directory has no text), and at most
//! a stated size, checked before anything is allocated. Every file the command line reads goes
//! through [`read_limited`]: config and scenario files, map files, recordings, experiment
//! shards.

use std::fs::{self, File};
use std::io::{self, Read};
use std::path::Path;

use hgmp_model::map::MAX_SIDE;
use hgmp_model::memory::show_bytes;

/// How large a kind of file may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    /// At most this many bytes.
    pub bytes: u64,
    /// What the file is, for messages: "a config file".
    pub what: &'static str,
}

/// Config and scenario files: far more than any config needs (maps live in their own files).
pub const CONFIG: Limit = Limit {
    bytes: 1 << 20,
    what: "a config file",
};

/// Map files: a `MAX_SIDE` x `MAX_SIDE` map with `\r\n` line ends and room to spare.
pub const MAP: Limit = Limit {
    bytes: 2 * (MAX_SIDE as u64 + 2) * MAX_SIDE as u64,
    what: "a map file",
};

/// Recordings: 4 GiB (a paper mission of 1000 ticks takes 417 KB; the longest mission of the
/// largest team fits too).
pub const RECORDING: Limit = Limit {
    bytes: 4 << 30,
    what: "a recording",
};

/// The CSV and JSON files of an experiment's shards, read back by `merge`.
pub const RESULTS: Limit = Limit {
    bytes: 1 << 30,
    what: "an experiment's output file",
};

impl Limit {
    fn refuse(&self, what_it_is: String) -> io::Error {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{what_it_is}; {} must be a regular file of at most {}",
                self.what,
                show(self.bytes)
            ),
        )
    }
}

/// `1 MiB (1048576 bytes)`, or `33570816 bytes` when that is not a round number.
fn show(bytes: u64) -> String {
    let human = show_bytes(bytes);
    if human.contains('.') || human.ends_with("bytes") {
        format!("{bytes} bytes")
    } else {
        format!("{human} ({bytes} bytes)")
    }
}

/// What kind of file `t` is, if not a regular one.
fn kind(t: fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// The bytes of the file at `path`, if it is a regular file of at most `limit.bytes`.
///
/// The kind is checked before the file is opened (opening a FIFO would wait for a writer) and
/// again on the open file; the size before the buffer is allocated, and a file that grows past
/// the limit while it is read is refused too. The error says what the file is and the limit.
pub fn read_limited(path: &Path, limit: Limit) -> io::Result<Vec<u8>> {
    let meta = fs::metadata(path)?;
    if !meta.is_file() {
        return Err(limit.refuse(format!("it is {}", kind(meta.file_type()))));
    }
    let file = File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(limit.refuse(format!("it is {}", kind(meta.file_type()))));
    }
    let too_big = |len: u64| limit.refuse(format!("it has {len} bytes"));
    if meta.len() > limit.bytes {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit.bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit.bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// As [`read_limited`], as UTF-8 text.
pub fn read_text(path: &Path, limit: Limit) -> io::Result<String> {
    String::from_utf8(read_limited(path, limit)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "the file is not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A directory of the test's own, removed when the test ends.
    fn scratch() -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix("hgmp-config-files-")
            .tempdir()
            .unwrap()
    }

    #[test]
    fn regular_files_within_the_limit_are_read() {
        let dir = scratch();
        let p = dir.path().join("ok.toml");
        fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_text(&p, CONFIG).unwrap(), "x = 1\n");
        let exact = Limit { bytes: 6, ..CONFIG };
        assert_eq!(read_limited(&p, exact).unwrap().len(), 6);
    }

    #[test]
    fn devices_directories_fifos_and_big_files_are_refused() {
        let scratch = scratch();
        let big = scratch.path().join("big.toml");
        File::create(&big)
            .unwrap()
            .set_len(CONFIG.bytes + 1)
            .unwrap();
        let e = read_limited(&big, CONFIG).unwrap_err().to_string();
        assert_eq!(
            e,
            "it has 1048577 bytes; a config file must be a regular file of at most 1 MiB \
             (1048576 bytes)"
        );
        let dir = big.parent().unwrap();
        let e = read_limited(dir, MAP).unwrap_err().to_string();
        assert_eq!(
            e,
            "it is a directory; a map file must be a regular file of at most 33570816 bytes"
        );
        for (path, kind) in [
            ("/dev/zero", "a character device"),
            ("/dev/urandom", "a character device"),
        ] {
            if Path::new(path).exists() {
                let e = read_limited(Path::new(path), RECORDING).unwrap_err();
                assert!(e.to_string().starts_with(&format!("it is {kind};")), "{e}");
                assert!(e.to_string().contains("at most 4 GiB"), "{e}");
            }
        }
        // A FIFO without a writer: refused at once, not waited on.
        let fifo = scratch.path().join("fifo");
        if std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
        {
            let e = read_limited(&fifo, CONFIG).unwrap_err().to_string();
            assert!(e.starts_with("it is a FIFO;"), "{e}");
        }
    }
}
