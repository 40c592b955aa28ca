//! Broken map files, and maps that parse but do not fit the mission or are no map files, each
//! with the text its error message must contain: the line (or path) and the reason.

mod support;

use std::fs;
use std::path::Path;

use hgmp_config::ConfigError;
use support::{Case, check, error_of, scratch};

/// (label, map text, substrings of the message, after the map's path)
type MapCase = (&'static str, &'static str, &'static [&'static str]);

const MAPS: &[MapCase] = &[
    (
        "empty file",
        "",
        &["line 1: missing header line `type octile`"],
    ),
    (
        "no type line",
        "height 3\nwidth 8\nmap\n",
        &["line 1: expected `type octile`, found `height 3`"],
    ),
    (
        "other map type",
        "type hex\nheight 3\nwidth 8\nmap\n",
        &["line 1: map type `hex` is not supported"],
    ),
    (
        "height and width swapped",
        "type octile\nwidth 8\nheight 3\nmap\n",
        &["line 2: expected `height <number>`"],
    ),
    (
        "non-numeric height",
        "type octile\nheight three\nwidth 8\nmap\n",
        &["line 2: height `three` is not a whole number"],
    ),
    (
        "zero width",
        "type octile\nheight 3\nwidth 0\nmap\n",
        &["line 3: width is 0"],
    ),
    (
        "width above 4096",
        "type octile\nheight 3\nwidth 4097\nmap\n",
        &["line 3: width 4097 is too large (at most 4096)"],
    ),
    (
        "missing map line",
        "type octile\nheight 3\nwidth 8\n........\n",
        &["line 4: expected `map`, found `........`"],
    ),
    (
        "header only",
        "type octile\nheight 3\nwidth 8\n",
        &["line 4: missing header line `map`"],
    ),
    (
        "short row",
        "type octile\nheight 3\nwidth 8\nmap\n........\n.......\n........\n",
        &["line 6: row 2 has 7 tiles, expected 8"],
    ),
    (
        "long row with CRLF",
        "type octile\r\nheight 3\r\nwidth 8\r\nmap\r\n........\r\n........\r\n.........\r\n",
        &["line 7: row 3 has 9 tiles, expected 8"],
    ),
    (
        "unknown tile",
        "type octile\nheight 3\nwidth 8\nmap\n...x....\n........\n........\n",
        &[
            "line 5: row 1, column 4: unknown tile 'x'",
            "passable: `.` `G` `S`",
        ],
    ),
    (
        "too few rows",
        "type octile\nheight 3\nwidth 8\nmap\n........\n........\n",
        &["line 7: too few rows: expected 3 rows of the map, found 2"],
    ),
    (
        "too many rows",
        "type octile\nheight 3\nwidth 8\nmap\n........\n........\n........\n........\n",
        &["line 8: too many rows"],
    ),
];

#[test]
fn broken_maps() {
    let dir = scratch("maps");
    for (i, (label, text, needles)) in MAPS.iter().enumerate() {
        let file = format!("bad{i}.map");
        fs::write(dir.join(&file), text).expect("write map");
        let config = format!("[grid]\nmap = \"{file}\"\n");
        let e = error_of(&config, &dir, &[]);
        let path = dir.join(&file);
        let head = format!("`grid.map` = \"{file}\": {} line", path.display());
        check(label, &e, &[head.as_str()]);
        check(label, &e, needles);
        assert!(matches!(e, ConfigError::Map { .. }), "{label}: {e:?}");
    }
    assert!(MAPS.len() >= 8);
}

#[test]
fn maps_that_parse_but_do_not_fit() {
    let dir = scratch("misfits");
    let good = "type octile\nheight 3\nwidth 8\nmap\n........\n.@@@@@@.\n........\n";
    fs::write(dir.join("good.map"), good).expect("write");
    fs::write(
        dir.join("tiny.map"),
        "type octile\nheight 1\nwidth 1\nmap\n.\n",
    )
    .expect("write");
    fs::write(
        dir.join("walls.map"),
        "type octile\nheight 1\nwidth 3\nmap\n@@@\n",
    )
    .expect("write");
    fs::write(
        dir.join("latin1.map"),
        b"type octile\nheight 1\nwidth 2\nmap\n.\xe9\n",
    )
    .expect("write");
    let cases: &[Case] = &[
        (
            "map and random obstacles",
            "[grid]\nmap = \"good.map\"\nobstacles = 0.2\n",
            &[],
            &[r#"`grid.obstacles` = 0.2 cannot be combined with `grid.map` = "good.map""#],
        ),
        (
            "map and a different width",
            "[grid]\nmap = \"good.map\"\nwidth = 50\n",
            &[],
            &[r#"`grid.width` = 50 differs from the map: `grid.map` = "good.map" is 8 tiles wide"#],
        ),
        (
            "map and a different height",
            "[grid]\nmap = \"good.map\"\nheight = 4\nwidth = 8\n",
            &[],
            &[
                "`grid.height` = 4 differs from the map",
                "is 3 tiles high (leave `grid.height` out or set it to 3)",
            ],
        ),
        (
            "more tasks than the map's free tiles",
            "[grid]\nmap = \"good.map\"\n",
            &[],
            &[
                r#"`tasks.count` = 50 (default) is out of range (allowed: 1..=17, fewer than the 18 free tiles of map "good.map")"#,
            ],
        ),
        (
            "one-tile map",
            "[grid]\nmap = \"tiny.map\"\n",
            &[],
            &[r#"`grid.map` = "tiny.map" has 1 tile"#],
        ),
        (
            "map without free tiles",
            "[grid]\nmap = \"walls.map\"\n[tasks]\ncount = 1\n",
            &[],
            &[
                "`tasks.count` = 1 is out of range (allowed: none: the count must be fewer than the 0 free tiles",
            ],
        ),
        (
            "map that is not UTF-8",
            "[grid]\nmap = \"latin1.map\"\n",
            &[],
            &[r#"`grid.map` = "latin1.map": cannot read"#],
        ),
        (
            "map given by override, blamed on it",
            "",
            &["grid.map=good.map"],
            &["override `grid.map=good.map`: `tasks.count` = 50 (default) is out of range"],
        ),
    ];
    for (label, text, overrides, needles) in cases {
        check(label, &error_of(text, &dir, overrides), needles);
    }
}

/// `grid.map` must name a regular file of at most the size of the largest map: a directory, a
/// device (`/dev/zero` never ends) or a huge file is refused before it is read.
#[test]
fn maps_that_are_not_map_files() {
    let dir = scratch("not-files");
    fs::create_dir_all(dir.join("sub")).expect("dir");
    let big = fs::File::create(dir.join("big.map")).expect("create");
    big.set_len(2 * 4098 * 4096 + 1).expect("sparse file");
    let limit = "a map file must be a regular file of at most 33570816 bytes";
    let mut cases = vec![
        ("sub", "it is a directory; "),
        ("big.map", "it has 33570817 bytes; "),
    ];
    if Path::new("/dev/zero").exists() {
        cases.push(("/dev/zero", "it is a character device; "));
    }
    for (name, needle) in cases {
        let e = error_of(&format!("[grid]\nmap = \"{name}\"\n"), &dir, &[]);
        check(
            name,
            &e,
            &[
                &format!("`grid.map` = \"{name}\": cannot read"),
                needle,
                limit,
            ],
        );
        assert!(matches!(e, ConfigError::MapRead { .. }), "{name}: {e:?}");
    }
}
