//! The world's output to its launcher (progress lines, supervision lines, reports as blocks),
//! read by a thread of its own, and the lines the launcher writes back.

use crate::supervise::{BlockKind, LauncherLine, WorldLine};
use std::io::{BufRead, BufReader, Read, Write};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

/// What the world's output carries to its launcher (read by a thread of its own).
pub(super) enum FromWorld {
    /// A line (never a block's: those come as `Block`).
    Line(WorldLine),
    /// A block and its bytes.
    Block(BlockKind, String),
    /// Its output ended: the world exited (or closed it).
    End,
}

/// Read the world's output lines and blocks into a channel.
pub(super) fn read_world(out: std::process::ChildStdout) -> Receiver<FromWorld> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut r = BufReader::new(out);
        loop {
            let mut line = String::new();
            match r.read_line(&mut line) {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
            let line = line.trim_end_matches('\n');
            let msg = match WorldLine::parse(line) {
                Some(WorldLine::Block { kind, len }) => {
                    let mut bytes = vec![0; len];
                    if r.read_exact(&mut bytes).is_err() {
                        break;
                    }
                    FromWorld::Block(kind, String::from_utf8_lossy(&bytes).into_owned())
                }
                Some(l) => FromWorld::Line(l),
                None => continue,
            };
            if tx.send(msg).is_err() {
                return;
            }
        }
        let _ = tx.send(FromWorld::End);
    });
    rx
}

/// How often the launcher looks at its agent processes while it waits for the world.
pub(super) const WATCH: Duration = Duration::from_millis(10);

/// Write a line to the world (a world that is gone shows as the end of its output).
pub(super) fn tell(to_world: &mut Option<std::process::ChildStdin>, line: &LauncherLine) {
    if let Some(w) = to_world.as_mut() {
        let _ = writeln!(w, "{}", line.line());
        let _ = w.flush();
    }
}
