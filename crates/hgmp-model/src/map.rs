//! The MovingAI `.map` grid format (header `type`, `height`, `width`, `map`, then rows).
//! `.` `G` `S` are passable, `@` `O` `T` `W` are not. Parsing only; reading the file is the
//! caller's job.

use thiserror::Error;

/// A parsed map: its size and blocked mask, row-major, `true` = blocked.
#[derive(Clone, Debug, PartialEq)]
pub struct MapFile {
    pub width: u32,
    pub height: u32,
    pub blocked: Vec<bool>,
}

/// What is wrong with a map, and on which line (1-based).
#[derive(Clone, Debug, PartialEq, Error)]
#[error("line {line}: {message}")]
pub struct MapError {
    pub line: usize,
    pub message: String,
}

/// Parse the text of a MovingAI map.
pub fn parse_movingai(text: &str) -> Result<MapFile, MapError> {
    let _ = text;
    todo!("helper: MovingAI parser")
}
