//! Broken configs, overrides and maps, each with the text its error message must contain: the
//! key (or line) and the reason. Also: no input makes the loader panic.
//!
//! Longer than the house's ~600 lines on purpose: it is a table of cases, one per bad input,
//! each beside the message it must give; split, the same table would only be harder to read.

use std::fs;
use std::path::{Path, PathBuf};

use hgmp_config::{ConfigError, load, parse};

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("hgmp-config-bad-input")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn error_of(text: &str, base: &Path, overrides: &[&str]) -> ConfigError {
    let overrides: Vec<String> = overrides.iter().map(|s| (*s).to_owned()).collect();
    match parse(text, base, &overrides) {
        Ok(p) => panic!("expected an error for {text:?} {overrides:?}, got {p:?}"),
        Err(e) => e,
    }
}

fn check(label: &str, e: &ConfigError, needles: &[&str]) {
    let message = e.to_string();
    for needle in needles {
        assert!(
            message.contains(needle),
            "{label}: message\n  {message}\ndoes not contain\n  {needle}"
        );
    }
}

/// (label, config text, overrides, substrings of the message)
type Case = (
    &'static str,
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
);

const CONFIGS: &[Case] = &[
    (
        "unclosed table header",
        "[grid\nwidth = 3\n",
        &[],
        &["TOML parse error at line 1, column"],
    ),
    (
        "double equals",
        "[grid]\nwidth = = 3\n",
        &[],
        &["TOML parse error at line 2, column 9"],
    ),
    (
        "duplicate key",
        "[grid]\nwidth = 3\nwidth = 4\n",
        &[],
        &["TOML parse error at line 3", "duplicate key"],
    ),
    (
        "misspelt key",
        "[grid]\nwidht = 5\n",
        &[],
        &["unknown key `grid.widht` (did you mean `grid.width`?)"],
    ),
    (
        "misspelt section",
        "[gird]\nwidth = 5\n",
        &[],
        &["unknown key `gird` (did you mean `grid`?)"],
    ),
    (
        "key outside its section",
        "hunters = 4\n",
        &[],
        &["unknown key `hunters` (did you mean `agents.hunters`?)"],
    ),
    (
        "upper-case key",
        "[grid]\nWidth = 5\n",
        &[],
        &["unknown key `grid.Width` (did you mean `grid.width`?)"],
    ),
    (
        "unknown nested key",
        "[agents.speed]\nrunner = 2\n",
        &[],
        &["unknown key `agents.speed.runner`"],
    ),
    (
        "unrelated key",
        "[grid]\ncolour = \"red\"\n",
        &[],
        &["unknown key `grid.colour`"],
    ),
    (
        "string for an integer",
        "[gatherer]\nqueue = \"four\"\n",
        &[],
        &[r#"`gatherer.queue` = "four" has the wrong type (expected an integer, found a string)"#],
    ),
    (
        "float for an integer",
        "[tasks]\ncount = 5.5\n",
        &[],
        &["`tasks.count` = 5.5 has the wrong type (expected an integer, found a float)"],
    ),
    (
        "string for a number",
        "[hunter]\nalpha = \"0.3\"\n",
        &[],
        &["`hunter.alpha`", "expected a number, found a string"],
    ),
    (
        "integer for a boolean",
        "[mission]\nperpetual = 1\n",
        &[],
        &["`mission.perpetual` = 1 has the wrong type (expected true or false, found an integer)"],
    ),
    (
        "date for an integer",
        "[mission]\nseed = 1979-05-27\n",
        &[],
        &["`mission.seed` = 1979-05-27", "found a date-time"],
    ),
    (
        "value for a section",
        "grid = 5\n",
        &[],
        &["`grid` = 5 has the wrong type (expected a table (section [grid])"],
    ),
    (
        "table for a value",
        "[grid.width]\nx = 1\n",
        &[],
        &["`grid.width` = {...} has the wrong type", "found a table"],
    ),
    (
        "array for a string",
        "scheme = [\"single-type\"]\n",
        &[],
        &["`scheme` = [...] has the wrong type"],
    ),
    (
        "array of sections",
        "[[grid]]\nwidth = 3\n",
        &[],
        &["`grid` = [...] has the wrong type", "found an array"],
    ),
    (
        "unknown auction price",
        "[auction]\nprice = \"third\"\n",
        &[],
        &[r#"`auction.price` = "third" is not allowed (allowed: "second", "first")"#],
    ),
    (
        "unknown scheme",
        "scheme = \"two-type\"\n",
        &[],
        &[r#"`scheme` = "two-type" is not allowed (allowed: "hunter-gatherer", "single-type")"#],
    ),
    (
        "choice in the wrong case",
        "[bargain]\norder = \"Random\"\n",
        &[],
        &[r#"`bargain.order` = "Random" is not allowed"#],
    ),
    (
        "connectivity 6",
        "[grid]\nconnectivity = 6\n",
        &[],
        &["`grid.connectivity` = 6 is not allowed (allowed: 4, 8)"],
    ),
    (
        "queue 0",
        "[gatherer]\nqueue = 0\n",
        &[],
        &[
            r#"`gatherer.queue` = 0 is out of range (allowed: 1..=10 with gatherer.ordering = "optimal")"#,
        ],
    ),
    (
        "queue 11 with optimal ordering",
        "[gatherer]\nqueue = 11\n",
        &[],
        &["= 11 is out of range (allowed: 1..=10 with"],
    ),
    (
        "queue 65 with greedy ordering",
        "[gatherer]\nqueue = 65\nordering = \"greedy\"\n",
        &[],
        &[
            r#"`gatherer.queue` = 65 is out of range (allowed: 1..=64 with gatherer.ordering = "greedy")"#,
        ],
    ),
    (
        "negative width",
        "[grid]\nwidth = -3\n",
        &[],
        &["`grid.width` = -3 is out of range (allowed: 1..=4096)"],
    ),
    (
        "height above 4096",
        "[grid]\nheight = 5000\n",
        &[],
        &["`grid.height` = 5000 is out of range (allowed: 1..=4096)"],
    ),
    (
        "huge integer",
        "[grid]\nheight = 9223372036854775807\n",
        &[],
        &["`grid.height` = 9223372036854775807 is out"],
    ),
    (
        "one-tile grid",
        "[grid]\nwidth = 1\nheight = 1\n",
        &[],
        &["`grid.width` = 1 and `grid.height` = 1 make 1 tile; a mission needs at least 2 tiles"],
    ),
    (
        "obstacles 0.9",
        "[grid]\nobstacles = 0.9\n",
        &[],
        &["`grid.obstacles` = 0.9 is out of range (allowed: 0 <= p < 0.9)"],
    ),
    (
        "negative obstacles",
        "[grid]\nobstacles = -0.1\n",
        &[],
        &["`grid.obstacles` = -0.1 is out of range"],
    ),
    (
        "nan",
        "[hunter]\nalpha = nan\n",
        &[],
        &["`hunter.alpha` = nan is not a finite number (allowed: 0..=10)"],
    ),
    (
        "infinity",
        "[reward]\nextra = inf\n",
        &[],
        &["`reward.extra` = inf is not a finite number (allowed: >= 0)"],
    ),
    (
        "minus infinity",
        "[cost]\nrho_hunter = -inf\n",
        &[],
        &["`cost.rho_hunter` = -inf is not a finite number"],
    ),
    (
        "negative reward",
        "[reward]\nhunt = -1\n",
        &[],
        &["`reward.hunt` = -1.0 is out of range (allowed: >= 0)"],
    ),
    (
        "beta above 10",
        "[gatherer]\nbeta = 10.5\n",
        &[],
        &["`gatherer.beta` = 10.5 is out of range (allowed: 0..=10)"],
    ),
    (
        "hunter blind to its neighbours",
        "[hunter]\nsensing_radius = 1.0\n",
        &[],
        &["`hunter.sensing_radius` = 1.0 is out of range (allowed: 1.5..=50)"],
    ),
    (
        "gatherer radius 0",
        "[gatherer]\nsensing_radius = 0\n",
        &[],
        &["`gatherer.sensing_radius` = 0.0 is out of range (allowed: 0 < r <= 50)"],
    ),
    (
        "both rho 0",
        "[cost]\nrho_hunter = 0\nrho_gatherer = 0.0\n",
        &[],
        &["`cost.rho_gatherer` are both 0"],
    ),
    (
        "no hunters in the hunter-gatherer scheme",
        "[agents]\nhunters = 0\n",
        &[],
        &[
            r#"`agents.hunters` = 0 is out of range (allowed: 1..=1024 with scheme = "hunter-gatherer")"#,
        ],
    ),
    (
        "single-type with nobody",
        "scheme = \"single-type\"\n[agents]\nhunters = 0\ngatherers = 0\n",
        &[],
        &[
            "`agents.generalists` = 0 (default: hunters + gatherers) is out of range (allowed: 1..=2048)",
        ],
    ),
    (
        "too many gatherers",
        "[agents]\ngatherers = 1025\n",
        &[],
        &["`agents.gatherers` = 1025 is out of range"],
    ),
    (
        "speed 11",
        "[agents.speed]\nhunter = 11\n",
        &[],
        &["`agents.speed.hunter` = 11 is out of range (allowed: 1..=10)"],
    ),
    (
        "unknown start",
        "[agents]\nstart = \"corner\"\n",
        &[],
        &[r#"(allowed: "border", "random")"#],
    ),
    (
        "more tasks than tiles",
        "[grid]\nwidth = 10\nheight = 10\n[tasks]\ncount = 100\n",
        &[],
        &[
            "`tasks.count` = 100 is out of range (allowed: 1..=99, fewer than the 100 tiles of the 10 x 10 grid)",
        ],
    ),
    (
        "more tasks than expected free tiles",
        "[grid]\nwidth = 10\nheight = 10\nobstacles = 0.5\n[tasks]\ncount = 50\n",
        &[],
        &[
            "`tasks.count` = 50 is out of range (allowed: 1..=49, fewer than the 50 free tiles expected",
        ],
    ),
    (
        "default task count on a small grid",
        "[grid]\nwidth = 5\nheight = 5\n",
        &[],
        &["`tasks.count` = 50 (default) is out of range (allowed: 1..=24"],
    ),
    (
        "no tasks",
        "[tasks]\ncount = 0\n",
        &[],
        &["`tasks.count` = 0 is out of range (allowed: 1..=9999, fewer than"],
    ),
    (
        "more than 100000 tasks",
        "[grid]\nwidth = 4096\n[tasks]\ncount = 100001\n",
        &[],
        &["(allowed: 1..=100000)"],
    ),
    (
        "negative seed",
        "[mission]\nseed = -1\n",
        &[],
        &["`mission.seed` = -1 is out of range (allowed: 0..=9223372036854775807)"],
    ),
    (
        "seed beyond i64, by override",
        "",
        &["mission.seed=9223372036854775808"],
        &[
            "override `mission.seed=9223372036854775808`: `mission.seed` = 9223372036854775808 \
             is out of range (allowed: 0..=9223372036854775807)",
        ],
    ),
    (
        "a team beyond i64, by override",
        "",
        &["agents.hunters=-99999999999999999999"],
        &["`agents.hunters` = -99999999999999999999 is out of range (allowed: "],
    ),
    (
        "no iterations",
        "[mission]\niterations = 0\n",
        &[],
        &["`mission.iterations` = 0 is out of range (allowed: 1..=10000000)"],
    ),
    (
        "patience 0",
        "[hunter]\npatience = 0\n",
        &[],
        &["`hunter.patience` = 0 is out of range (allowed: 1..=1000000)"],
    ),
    (
        "forget 0",
        "[map]\nforget_after = 0\n",
        &[],
        &["`map.forget_after` = 0 is out of range"],
    ),
    (
        "empty map path",
        "[grid]\nmap = \"\"\n",
        &[],
        &[r#"`grid.map` = "" is not allowed (allowed: a path to a MovingAI .map file)"#],
    ),
    (
        "missing map",
        "[grid]\nmap = \"nope.map\"\n",
        &[],
        &[r#"`grid.map` = "nope.map": cannot read "#, "nope.map"],
    ),
    (
        "quoted dotted key",
        "\"grid.width\" = 5\n",
        &[],
        &["unknown key `\"grid.width\"` (did you mean `grid.width`?)"],
    ),
    (
        "empty key",
        "[grid]\n\"\" = 5\n",
        &[],
        &["unknown key `grid.\"\"`"],
    ),
    (
        "misspelt runtime key",
        "[runtime]\nphase_deadlin_ms = 250\n",
        &[],
        &["unknown key `runtime.phase_deadlin_ms` (did you mean `runtime.phase_deadline_ms`?)"],
    ),
    (
        "misspelt runtime section",
        "[runtim]\nspin_us = 5\n",
        &[],
        &["unknown key `runtim` (did you mean `runtime`?)"],
    ),
    (
        "runtime key outside its section",
        "join_timeout_ms = 100\n",
        &[],
        &["unknown key `join_timeout_ms` (did you mean `runtime.join_timeout_ms`?)"],
    ),
    (
        "unknown runtime key",
        "[runtime]\nretries = 3\n",
        &[],
        &["unknown key `runtime.retries`"],
    ),
    (
        "float for a timeout",
        "[runtime]\nworld_timeout_ms = 1.5\n",
        &[],
        &[
            "`runtime.world_timeout_ms` = 1.5 has the wrong type (expected an integer, found a float)",
        ],
    ),
    (
        "string for a timeout",
        "[runtime]\njoin_timeout_ms = \"20s\"\n",
        &[],
        &[
            r#"`runtime.join_timeout_ms` = "20s" has the wrong type (expected an integer, found a string)"#,
        ],
    ),
    (
        "phase deadline 0",
        "[runtime]\nphase_deadline_ms = 0\n",
        &[],
        &["`runtime.phase_deadline_ms` = 0 is out of range (allowed: 1..=3600000)"],
    ),
    (
        "join timeout above an hour",
        "[runtime]\njoin_timeout_ms = 3600001\n",
        &[],
        &["`runtime.join_timeout_ms` = 3600001 is out of range (allowed: 1..=3600000)"],
    ),
    (
        "negative world timeout",
        "[runtime]\nworld_timeout_ms = -1\n",
        &[],
        &["`runtime.world_timeout_ms` = -1 is out of range (allowed: 1..=3600000)"],
    ),
    (
        "spin above a second",
        "[runtime]\nspin_us = 1000001\n",
        &[],
        &["`runtime.spin_us` = 1000001 is out of range (allowed: 0..=1000000)"],
    ),
    (
        "huge spin",
        "[runtime]\nspin_us = 9223372036854775807\n",
        &[],
        &["`runtime.spin_us` = 9223372036854775807 is out of range"],
    ),
];

const OVERRIDES: &[Case] = &[
    (
        "override without =",
        "",
        &["gatherer.queue"],
        &["override `gatherer.queue` is malformed: expected KEY=VALUE"],
    ),
    (
        "override with an empty key",
        "",
        &["=5"],
        &["override `=5` is malformed: the key before `=` is empty"],
    ),
    (
        "override of an unknown key",
        "",
        &["grid.widht=5"],
        &["override `grid.widht=5`: unknown key `grid.widht` (did you mean `grid.width`?)"],
    ),
    (
        "override of a section",
        "",
        &["grid=5"],
        &["override `grid=5`: unknown key `grid` (did you mean `grid.width`?)"],
    ),
    (
        "override of a bare word",
        "",
        &["queue=5"],
        &["unknown key `queue` (did you mean `gatherer.queue`?)"],
    ),
    (
        "override out of range",
        "",
        &["gatherer.queue=0"],
        &[
            r#"override `gatherer.queue=0`: `gatherer.queue` = 0 is out of range (allowed: 1..=10 with gatherer.ordering = "optimal")"#,
        ],
    ),
    (
        "override with an unknown word",
        "",
        &["auction.price=third"],
        &[
            r#"override `auction.price=third`: `auction.price` = "third" is not allowed (allowed: "second", "first")"#,
        ],
    ),
    (
        "override of the wrong type",
        "",
        &["mission.perpetual=yes"],
        &[
            r#"`mission.perpetual` = "yes" has the wrong type (expected true or false, found a string)"#,
        ],
    ),
    (
        "override with an empty value",
        "",
        &["gatherer.queue="],
        &[r#"`gatherer.queue` = "" has the wrong type"#],
    ),
    (
        "override nan",
        "",
        &["hunter.beta=nan"],
        &["override `hunter.beta=nan`: `hunter.beta` = nan is not a finite number"],
    ),
    (
        "override into a value",
        "grid = 5\n",
        &["grid.width=3"],
        &["`grid` = 5 has the wrong type (expected a table"],
    ),
    (
        "later override wins",
        "",
        &["gatherer.queue=3", "gatherer.queue=99"],
        &["override `gatherer.queue=99`"],
    ),
    (
        "override of a misspelt runtime key",
        "",
        &["runtime.spin=5"],
        &[
            "override `runtime.spin=5`: unknown key `runtime.spin` (did you mean `runtime.spin_us`?)",
        ],
    ),
    (
        "override of the runtime section",
        "",
        &["runtime=5"],
        &[
            "override `runtime=5`: unknown key `runtime` (did you mean `runtime.phase_deadline_ms`?)",
        ],
    ),
    (
        "override of a timeout out of range",
        "[runtime]\nphase_deadline_ms = 250\n",
        &["runtime.phase_deadline_ms=0"],
        &[
            "override `runtime.phase_deadline_ms=0`: `runtime.phase_deadline_ms` = 0 is out of range (allowed: 1..=3600000)",
        ],
    ),
    (
        "override of a timeout with a unit",
        "",
        &["runtime.world_timeout_ms=10s"],
        &[
            r#"override `runtime.world_timeout_ms=10s`: `runtime.world_timeout_ms` = "10s" has the wrong type (expected an integer, found a string)"#,
        ],
    ),
    (
        "override that breaks a rule with the file",
        "[gatherer]\nqueue = 10\n",
        &["gatherer.ordering=optimal", "gatherer.queue=20"],
        &["`gatherer.queue` = 20 is out of range (allowed: 1..=10"],
    ),
    (
        "rule broken by an override, blamed on it",
        "[gatherer]\nqueue = 20\nordering = \"greedy\"\n",
        &["gatherer.ordering=optimal"],
        &[
            "override `gatherer.ordering=optimal`: `gatherer.queue` = 20 is out of range (allowed: 1..=10",
        ],
    ),
];

#[test]
fn broken_configs() {
    let dir = scratch("configs");
    for (label, text, overrides, needles) in CONFIGS {
        check(label, &error_of(text, &dir, overrides), needles);
    }
    assert!(CONFIGS.len() >= 25);
}

#[test]
fn broken_overrides() {
    let dir = scratch("overrides");
    for (label, text, overrides, needles) in OVERRIDES {
        check(label, &error_of(text, &dir, overrides), needles);
    }
    // An error from the file's own value does not name an override.
    let e = error_of("[gatherer]\nqueue = 20\n", &dir, &["hunter.alpha=0.4"]);
    assert!(!e.to_string().contains("override"), "{e}");
    let e = error_of(
        "[runtime]\nspin_us = -5\n",
        &dir,
        &["runtime.join_timeout_ms=9"],
    );
    assert!(!e.to_string().contains("override"), "{e}");
}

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

/// A config file is read like a map: a regular file of at most 1 MiB. `/dev/zero`, a FIFO
/// (which would block the open) or a directory is refused before anything is read.
#[test]
fn config_files_that_are_not_config_files() {
    let dir = scratch("not-configs");
    let big = dir.join("big.toml");
    fs::File::create(&big)
        .expect("create")
        .set_len((1 << 20) + 1)
        .expect("sparse file");
    let fifo = dir.join("fifo.toml");
    let made_fifo = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let mut cases = vec![
        (big, "it has 1048577 bytes; "),
        (dir.clone(), "it is a directory; "),
    ];
    if made_fifo {
        cases.push((fifo, "it is a FIFO; "));
    }
    for dev in ["/dev/zero", "/dev/urandom"] {
        if Path::new(dev).exists() {
            cases.push((PathBuf::from(dev), "it is a character device; "));
        }
    }
    for (path, needle) in cases {
        let e = load(&path, &[]).expect_err("not a config file");
        check(
            &path.display().to_string(),
            &e,
            &[
                &format!("cannot read {}: {needle}", path.display()),
                "a config file must be a regular file of at most 1 MiB (1048576 bytes)",
            ],
        );
        assert!(matches!(e, ConfigError::Read { .. }), "{e:?}");
    }
}

#[test]
fn load_names_the_file() {
    let dir = scratch("load");
    let path = dir.join("x.toml");
    fs::write(&path, "[gatherer]\nqueue = 0\n").expect("write");
    let e = load(&path, &[]).expect_err("queue 0");
    let expected = format!(
        "{}: `gatherer.queue` = 0 is out of range (allowed: 1..=10 with gatherer.ordering = \"optimal\")",
        path.display()
    );
    assert_eq!(e.to_string(), expected);

    fs::write(&path, "[grid]\nwidht = 5\n").expect("write");
    let e = load(&path, &[]).expect_err("typo");
    assert_eq!(
        e.to_string(),
        format!(
            "{}: unknown key `grid.widht` (did you mean `grid.width`?)",
            path.display()
        )
    );

    fs::write(&path, "[grid]\nwidth = 100\n\n[tasks\n").expect("write");
    let e = load(&path, &[]).expect_err("syntax");
    check(
        "syntax in a file",
        &e,
        &[&format!("{}: TOML parse error at line 4", path.display())],
    );

    let missing = dir.join("missing.toml");
    let e = load(&missing, &[]).expect_err("missing file");
    check(
        "missing file",
        &e,
        &[&format!("cannot read {}", missing.display())],
    );
    assert!(matches!(e, ConfigError::Read { .. }));

    // A relative map is found next to the config file, not in the current directory.
    fs::write(
        dir.join("m.map"),
        "type octile\nheight 2\nwidth 2\nmap\n..\n.x\n",
    )
    .expect("write");
    fs::write(&path, "[grid]\nmap = \"m.map\"\n[tasks]\ncount = 1\n").expect("write");
    let e = load(&path, &[]).expect_err("bad map");
    check(
        "map next to the file",
        &e,
        &[&format!(
            "{} line 6: row 2, column 2",
            dir.join("m.map").display()
        )],
    );
}

#[test]
fn no_input_panics() {
    let paper =
        fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/paper.toml"))
            .expect("paper.toml");
    let dir = scratch("no-panic");
    let chars: Vec<char> = paper.chars().collect();
    // Every prefix, and the text with each one character removed or replaced.
    for i in 0..chars.len() {
        let prefix: String = chars[..i].iter().collect();
        let _ = parse(&prefix, &dir, &[]);
        let removed: String = chars[..i].iter().chain(&chars[i + 1..]).collect();
        let _ = parse(&removed, &dir, &[]);
        for c in ['"', '[', '=', '0', '-', '\n', 'x', '.'] {
            let replaced: String = chars[..i]
                .iter()
                .chain(std::iter::once(&c))
                .chain(&chars[i + 1..])
                .collect();
            let _ = parse(&replaced, &dir, &[]);
        }
    }
    // Odd overrides.
    for o in [
        "",
        "=",
        "==",
        ".=1",
        "a.=1",
        ".a=1",
        "grid..width=1",
        "grid.width=[1,",
        "grid.width={",
        "\u{0}=\u{0}",
    ] {
        let _ = parse("", &dir, &[o.to_owned()]);
    }
    // Odd values for every key.
    for k in hgmp_config::keys() {
        for v in [
            "-9223372036854775808",
            "9223372036854775807",
            "1e308",
            "-0.0",
            "nan",
            "\"\"",
            "[]",
            "{}",
            "1979-05-27",
        ] {
            let _ = parse("", &dir, &[format!("{}={v}", k.name)]);
        }
    }
}

/// `[[faults]]` and `[[restart.agents]]` are checked against the mission as the overrides left
/// it: a fault that cannot fire (an agent the team does not have, a tick after the last) and a
/// restart rule for nobody are refused, not dropped.
#[test]
fn faults_and_restart_rules_must_fit_the_mission() {
    let dir = scratch("fault-fit");
    let text = "[[faults]]\nkind = \"kill\"\ntarget = \"gatherer:1\"\nat = 10\n\
                [[faults]]\nkind = \"stop\"\ntarget = \"hunter\"\nevery = 100\nuntil = 900\nduration = 5\n\
                [[restart.agents]]\ntarget = \"hunter:3\"\npolicy = \"always\"\n";
    hgmp_config::parse_mission(text, &dir, &[]).expect("fits the paper's mission");
    let cases: &[(&[&str], &str)] = &[
        (
            &["agents.gatherers=1"],
            "faults[0] (kill gatherer:1 at=10): target \"gatherer:1\" names an agent the mission \
             does not have: `agents.gatherers` = 1 (allowed: gatherer:0 to gatherer:0)",
        ),
        (
            &["mission.iterations=10"],
            "faults[0] (kill gatherer:1 at=10): `at` = 10 is after the mission: `at` must be at \
             most the mission's last tick, 9 (`mission.iterations` = 10)",
        ),
        (
            &["mission.iterations=500"],
            "faults[1] (stop hunter every=100 from=100 until=900 duration=5): `until` = 900 is \
             after the mission",
        ),
        (
            &["agents.hunters=3"],
            "restart.agents[0]: target \"hunter:3\" names an agent the mission does not have: \
             `agents.hunters` = 3 (allowed: hunter:0 to hunter:2)",
        ),
    ];
    for (overrides, says) in cases {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let e = hgmp_config::parse_mission(text, &dir, &o).expect_err(says);
        check(says, &e, &[says]);
        assert!(matches!(e, ConfigError::Fault { .. }), "{e:?}");
    }
    let p = parse("", &dir, &[]).expect("the paper");
    let e = hgmp_config::faults::parse_fault_for("kill gatherer:7 at=10", &p).unwrap_err();
    assert_eq!(
        e.to_string(),
        "--fault \"kill gatherer:7 at=10\": target \"gatherer:7\" names an agent the mission \
         does not have: `agents.gatherers` = 2 (allowed: gatherer:0 to gatherer:1)"
    );
}
