//! Broken configs, each with the text its error message must contain: the key and the reason.

mod support;

use support::{Case, check, error_of, scratch};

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
        "the allocator as a table of the scheme",
        "[scheme]\nallocator = \"cbba\"\n",
        &[],
        &[r#"`scheme.allocator` is not a key: use the key `allocator` (allocator = "cbba")"#],
    ),
    (
        "the allocator as a dotted key of the scheme",
        "scheme.allocator = \"greedy\"\n",
        &[],
        &[r#"`scheme.allocator` is not a key: use the key `allocator` (allocator = "greedy")"#],
    ),
    (
        "the allocator as a quoted dotted key",
        "\"scheme.allocator\" = \"ssi\"\n",
        &[],
        &[r#"`scheme.allocator` is not a key: use the key `allocator` (allocator = "ssi")"#],
    ),
    (
        "an allocator with the single-type scheme",
        "scheme = \"single-type\"\nallocator = \"cbba\"\n",
        &[],
        &[r#"`allocator` = "cbba" needs scheme = "hunter-gatherer": with scheme = "single-type""#],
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
    (
        "negative latency",
        "[comms]\nlatency_to_hunter = -1\n",
        &[],
        &["`comms.latency_to_hunter` = -1 is out of range (allowed: 0..=1000)"],
    ),
    (
        "latency as a number of seconds",
        "[comms]\nlatency_to_gatherer = 0.5\n",
        &[],
        &["comms.latency_to_gatherer", "an integer"],
    ),
    (
        "huge latency",
        "",
        &["comms.latency_to_gatherer=5000"],
        &["`comms.latency_to_gatherer` = 5000 is out of range (allowed: 0..=1000)"],
    ),
    (
        "certain loss",
        "[comms]\nloss = 1.0\n",
        &[],
        &["`comms.loss` = 1.0 is out of range (allowed: 0 <= p < 1)"],
    ),
    (
        "negative loss",
        "",
        &["comms.loss=-0.1"],
        &["`comms.loss` = -0.1 is out of range (allowed: 0 <= p < 1)"],
    ),
    (
        "loss not a number",
        "[comms]\nloss = nan\n",
        &[],
        &["comms.loss"],
    ),
    (
        "range zero",
        "[comms]\nrange = 0\n",
        &[],
        &[
            "`comms.range` = 0.0 is out of range",
            "leave it out for unlimited",
        ],
    ),
    (
        "negative range",
        "",
        &["comms.range=-3"],
        &["`comms.range` = -3.0 is out of range"],
    ),
    (
        "range as a word",
        "[comms]\nrange = \"far\"\n",
        &[],
        &["comms.range", "a number"],
    ),
    (
        "unknown board",
        "[comms]\nboard = \"local\"\n",
        &[],
        &["`comms.board`", "\"global\", \"in_range\""],
    ),
    (
        "timeout zero",
        "[comms]\ntimeout = 0\n",
        &[],
        &["`comms.timeout` = 0 is out of range (allowed: 1..=100000)"],
    ),
    (
        "misspelt comms key",
        "[comms]\nlatency = 2\n",
        &[],
        &["unknown key `comms.latency`"],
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
