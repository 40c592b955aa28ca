//! The MovingAI `.map` grid format (header `type`, `height`, `width`, `map`, then rows).
//! `.` `G` `S` are passable, `@` `O` `T` `W` are not. Parsing only; reading the file is the
//! caller's job.

use thiserror::Error;

/// Largest width or height a map may have, as for `grid.width` and `grid.height`.
pub const MAX_SIDE: u32 = 4096;

/// A parsed map: its size and blocked mask, row-major, `true` = blocked.
#[derive(Clone, Debug, PartialEq)]
pub struct MapFile {
    pub width: u32,
    pub height: u32,
    pub blocked: Vec<bool>,
}

impl MapFile {
    /// Number of passable tiles.
    pub fn free_tiles(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }
}

/// What is wrong with a map, and on which line (1-based).
#[derive(Clone, Debug, PartialEq, Error)]
#[error("line {line}: {message}")]
pub struct MapError {
    pub line: usize,
    pub message: String,
}

fn fail<T>(line: usize, message: impl Into<String>) -> Result<T, MapError> {
    Err(MapError {
        line,
        message: message.into(),
    })
}

/// The tile characters, for error messages.
const LEGEND: &str = "passable: `.` `G` `S`; blocked: `@` `O` `T` `W`";

/// Parse the text of a MovingAI map.
///
/// Strict: the four header lines must come in the MovingAI order, and there must be exactly
/// `height` rows of exactly `width` tiles. Tolerated: `\r\n` line ends, a leading byte-order mark,
/// spaces around header words, and empty lines after the last row.
pub fn parse_movingai(text: &str) -> Result<MapFile, MapError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate()
        .map(|(i, l)| (i + 1, l));

    let (line, type_line) = header_line(&mut lines, 1, "type octile")?;
    match words(type_line).as_slice() {
        ["type", "octile"] => {}
        ["type", other] => {
            return fail(
                line,
                format!("map type `{other}` is not supported (expected `type octile`)"),
            );
        }
        _ => {
            return fail(
                line,
                format!("expected `type octile`, found `{}`", type_line.trim()),
            );
        }
    }
    let height = size_line(&mut lines, 2, "height")?;
    let width = size_line(&mut lines, 3, "width")?;
    let (line, map_line) = header_line(&mut lines, 4, "map")?;
    if words(map_line).as_slice() != ["map"] {
        return fail(line, format!("expected `map`, found `{}`", map_line.trim()));
    }

    let (w, h) = (width as usize, height as usize);
    let mut blocked = Vec::new();
    let mut last_line = line;
    for row in 1..=h {
        let Some((line, text)) = lines.next() else {
            return fail(
                last_line + 1,
                format!(
                    "too few rows: expected {h} rows of the map, found {}",
                    row - 1
                ),
            );
        };
        last_line = line;
        let tiles = text.chars().count();
        if tiles != w {
            // A final newline after a short map yields one empty line: that row is missing, not
            // short.
            if tiles == 0 && lines.clone().all(|(_, l)| l.trim().is_empty()) {
                return fail(
                    line,
                    format!(
                        "too few rows: expected {h} rows of the map, found {}",
                        row - 1
                    ),
                );
            }
            return fail(line, format!("row {row} has {tiles} tiles, expected {w}"));
        }
        for (col, c) in text.chars().enumerate() {
            let is_blocked = match c {
                '.' | 'G' | 'S' => false,
                '@' | 'O' | 'T' | 'W' => true,
                other => {
                    return fail(
                        line,
                        format!(
                            "row {row}, column {}: unknown tile {other:?} ({LEGEND})",
                            col + 1
                        ),
                    );
                }
            };
            blocked.push(is_blocked);
        }
    }

    let mut extra = lines.filter(|(_, l)| !l.trim().is_empty());
    if let Some((line, _)) = extra.next() {
        let more = extra.count() + 1;
        return fail(
            line,
            format!(
                "too many rows: the header says height {h}, but {more} more non-empty line(s) follow"
            ),
        );
    }
    Ok(MapFile {
        width,
        height,
        blocked,
    })
}

fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// The next header line, or an error saying which one is missing.
fn header_line<'a>(
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    expected_line: usize,
    what: &str,
) -> Result<(usize, &'a str), MapError> {
    match lines.next() {
        Some((line, text)) if !text.trim().is_empty() => Ok((line, text)),
        Some((line, _)) => fail(
            line,
            format!("missing header line `{what}` (found an empty line)"),
        ),
        None => fail(
            expected_line,
            format!("missing header line `{what}` (the file ends here)"),
        ),
    }
}

/// A `height H` or `width W` header line, with 1 <= value <= MAX_SIDE.
fn size_line<'a>(
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    expected_line: usize,
    key: &str,
) -> Result<u32, MapError> {
    let what = if key == "height" {
        "height H"
    } else {
        "width W"
    };
    let (line, text) = header_line(lines, expected_line, what)?;
    let value = match words(text).as_slice() {
        [k, v] if *k == key => *v,
        [k] if *k == key => {
            return fail(
                line,
                format!("`{key}` has no value (expected `{key} <number>`)"),
            );
        }
        _ => {
            return fail(
                line,
                format!("expected `{key} <number>`, found `{}`", text.trim()),
            );
        }
    };
    if value.is_empty() || !value.bytes().all(|b| b.is_ascii_digit()) {
        return fail(line, format!("{key} `{value}` is not a whole number"));
    }
    match value.parse::<u64>() {
        Ok(0) => fail(
            line,
            format!("{key} is 0; a map needs at least 1 tile each way"),
        ),
        Ok(n) if n <= u64::from(MAX_SIDE) => Ok(n as u32),
        _ => fail(
            line,
            format!("{key} {value} is too large (at most {MAX_SIDE})"),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> MapError {
        match parse_movingai(text) {
            Ok(m) => panic!("expected an error, parsed {m:?}"),
            Err(e) => e,
        }
    }

    fn assert_err(text: &str, line: usize, needle: &str) {
        let e = err(text);
        assert_eq!(e.line, line, "{e}");
        assert!(
            e.message.contains(needle),
            "`{e}` does not contain `{needle}`"
        );
    }

    const SMALL: &str = "type octile\nheight 2\nwidth 3\nmap\n.@G\nSOT\n";

    #[test]
    fn parses_a_small_map() {
        let m = parse_movingai(SMALL).unwrap();
        assert_eq!(m.width, 3);
        assert_eq!(m.height, 2);
        assert_eq!(m.blocked, vec![false, true, false, false, true, true]);
        assert_eq!(m.free_tiles(), 3);
    }

    #[test]
    fn tolerates_crlf_no_final_newline_trailing_blank_lines_and_bom() {
        let expected = parse_movingai(SMALL).unwrap();
        let crlf = SMALL.replace('\n', "\r\n");
        assert_eq!(parse_movingai(&crlf).unwrap(), expected);
        assert_eq!(parse_movingai(SMALL.trim_end()).unwrap(), expected);
        assert_eq!(
            parse_movingai(&format!("{SMALL}\n\n  \n")).unwrap(),
            expected
        );
        assert_eq!(
            parse_movingai(&format!("\u{feff}{SMALL}")).unwrap(),
            expected
        );
        let spaced = "type  octile \nheight\t2\n width 3\nmap \n.@G\nSOT";
        assert_eq!(parse_movingai(spaced).unwrap(), expected);
    }

    #[test]
    fn all_tile_characters() {
        let m = parse_movingai("type octile\nheight 1\nwidth 7\nmap\n.GS@OTW\n").unwrap();
        assert_eq!(m.blocked, vec![false, false, false, true, true, true, true]);
    }

    #[test]
    fn header_errors() {
        assert_err("", 1, "missing header line `type octile`");
        assert_err("\n", 1, "missing header line `type octile`");
        assert_err("height 2\nwidth 3\nmap\n", 1, "expected `type octile`");
        assert_err("type hex\nheight 2\n", 1, "map type `hex` is not supported");
        assert_err("type octile\n", 2, "missing header line `height H`");
        assert_err("type octile", 2, "missing header line `height H`");
        assert_err(
            "type octile\nwidth 3\nheight 2\nmap\n",
            2,
            "expected `height <number>`",
        );
        assert_err("type octile\nheight\n", 2, "`height` has no value");
        assert_err(
            "type octile\nheight two\n",
            2,
            "height `two` is not a whole number",
        );
        assert_err(
            "type octile\nheight -2\n",
            2,
            "height `-2` is not a whole number",
        );
        assert_err("type octile\nheight 2.5\n", 2, "not a whole number");
        assert_err("type octile\nheight 0\n", 2, "height is 0");
        assert_err(
            "type octile\nheight 4097\n",
            2,
            "height 4097 is too large (at most 4096)",
        );
        assert_err(
            "type octile\nheight 99999999999999999999999\n",
            2,
            "too large",
        );
        assert_err("type octile\nheight 2 3\n", 2, "expected `height <number>`");
        assert_err(
            "type octile\nheight 2\nwidth x\n",
            3,
            "width `x` is not a whole number",
        );
        assert_err("type octile\nheight 2\nwidth 0\n", 3, "width is 0");
        assert_err(
            "type octile\nheight 2\nwidth 3\n",
            4,
            "missing header line `map`",
        );
        assert_err(
            "type octile\nheight 2\nwidth 3\nmaps\n",
            4,
            "expected `map`, found `maps`",
        );
        assert_err("type octile\nheight 2\nwidth 3\n...\n", 4, "expected `map`");
    }

    #[test]
    fn row_errors() {
        let head = "type octile\nheight 3\nwidth 4\nmap\n";
        assert_err(
            &format!("{head}....\n...\n....\n"),
            6,
            "row 2 has 3 tiles, expected 4",
        );
        assert_err(
            &format!("{head}....\n.....\n....\n"),
            6,
            "row 2 has 5 tiles, expected 4",
        );
        assert_err(
            &format!("{head}....\n....\n..x.\n"),
            7,
            "row 3, column 3: unknown tile 'x'",
        );
        assert_err(
            &format!("{head}....\n....\n.\t..\n"),
            7,
            "column 2: unknown tile '\\t'",
        );
        assert_err(
            &format!("{head}....\n\n....\n"),
            6,
            "row 2 has 0 tiles, expected 4",
        );
        assert_err(
            &format!("{head}....\n....\n"),
            7,
            "too few rows: expected 3 rows of the map, found 2",
        );
        assert_err(&format!("{head}....\n....\n\n\n"), 7, "too few rows");
        assert_err(
            &format!("{head}....\n....\n....\n....\n"),
            8,
            "too many rows",
        );
        assert_err(
            &format!("{head}....\n....\n....\n\n....\n"),
            9,
            "1 more non-empty line(s)",
        );
        assert_err(head, 5, "too few rows: expected 3 rows of the map, found 0");
        assert_err(&format!("{head}..é.\n"), 5, "unknown tile 'é'");
    }

    #[test]
    fn never_panics_on_odd_input() {
        for text in [
            "\r",
            "\r\n\r\n",
            "type octile\r",
            "type octile\nheight 1\nwidth 1\nmap\n\r",
            "type octile\nheight 4096\nwidth 4096\nmap\n",
            "\u{feff}",
            "type octile\nheight 1\nwidth 1\nmap\n.\n.",
        ] {
            let _ = parse_movingai(text);
        }
    }
}
