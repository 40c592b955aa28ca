//! The files under `config/`: the README documents exactly the keys of `keys()`, and every
//! shipped config and map loads to what it says it is.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use hgmp_config::{Mission, Runtime, keys, load, load_mission, parse, parse_mission};
use hgmp_model::map::parse_movingai;
use hgmp_model::params::{AuctionPrice, Obstacles, OfferOrder, Params, PlanOrdering, Scheme};

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config")
}

fn load_config(name: &str) -> Params {
    let path = config_dir().join(name);
    load(&path, &[]).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The key table of config/README.md as `keys()` would write it.
fn expected_table() -> String {
    let mut out = String::from("| key | default | allowed | meaning |\n|---|---|---|---|\n");
    for k in keys() {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            k.name, k.default, k.allowed, k.meaning
        ));
    }
    out
}

#[test]
fn readme_documents_every_key_and_only_those() {
    let readme = fs::read_to_string(config_dir().join("README.md")).expect("config/README.md");
    // The rows of the table that starts with the key table's header.
    let rows: Vec<Vec<String>> = readme
        .lines()
        .skip_while(|l| l.trim() != "| key | default | allowed | meaning |")
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim()
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_owned())
                .collect()
        })
        .collect();
    assert!(
        rows.iter().all(|r| r.len() == 4),
        "every row has 4 cells: {rows:?}"
    );
    let documented: BTreeSet<String> = rows
        .iter()
        .map(|r| r[0].trim_matches('`').to_owned())
        .collect();
    let known: BTreeSet<String> = keys().iter().map(|k| k.name.to_owned()).collect();
    let table = expected_table();
    assert_eq!(
        documented.difference(&known).collect::<Vec<_>>(),
        Vec::<&String>::new(),
        "README documents keys that do not exist; the table should be:\n{table}"
    );
    assert_eq!(
        known.difference(&documented).collect::<Vec<_>>(),
        Vec::<&String>::new(),
        "README misses keys; the table should be:\n{table}"
    );
    assert_eq!(rows.len(), keys().len(), "a key is documented twice");
    for k in keys() {
        let row = rows
            .iter()
            .find(|r| r[0] == format!("`{}`", k.name))
            .expect("row");
        assert_eq!(
            row[1..],
            [k.default, k.allowed, k.meaning],
            "README row of `{}` differs from keys(); the table should be:\n{table}",
            k.name
        );
    }
}

#[test]
fn paper_toml_is_the_paper() {
    assert_eq!(load_config("paper.toml"), Params::paper());
    let mission = load_mission(&config_dir().join("paper.toml"), &[]).expect("paper.toml");
    assert_eq!(
        mission,
        Mission {
            params: Params::paper(),
            runtime: Runtime::default(),
            faults: Vec::new(),
            restart: Default::default(),
            expect: Vec::new(),
        }
    );
}

#[test]
fn paper_toml_writes_out_every_key_but_the_map() {
    let text = fs::read_to_string(config_dir().join("paper.toml")).expect("paper.toml");
    let table: toml::Table = toml::from_str(&text).expect("paper.toml is TOML");
    let mut written = BTreeSet::new();
    flatten(&table, "", &mut written);
    let expected: BTreeSet<String> = keys()
        .iter()
        .map(|k| k.name.to_owned())
        // Not values: none (a map), unlimited (range), a formula (timeout).
        .filter(|k| !["grid.map", "comms.range", "comms.timeout"].contains(&k.as_str()))
        .collect();
    assert_eq!(written, expected);
}

fn flatten(table: &toml::Table, prefix: &str, out: &mut BTreeSet<String>) {
    for (k, v) in table {
        let name = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(t, &name, out),
            _ => {
                out.insert(name);
            }
        }
    }
}

#[test]
fn reference_toml_runs_as_the_authors_code() {
    let mut expected = Params::paper();
    expected.auction_price = AuctionPrice::First;
    expected.bargain_order = OfferOrder::GenerousFirst;
    expected.gatherer_ordering = PlanOrdering::Greedy;
    expected.gatherer_queue = 1;
    expected.gatherer_margins.alpha = 0.45;
    expected.gatherer_margins.beta = 0.45;
    expected.hunter_patience = 50;
    expected.hunter_sensing_radius = 3.0;
    expected.forget_after = 500;
    expected.comms.latency_to_hunter = 1;
    expected.comms.timeout = 2;
    assert_eq!(load_config("reference.toml"), expected);
}

#[test]
fn single_type_toml_is_the_baseline() {
    let mut expected = Params::paper();
    expected.scheme = Scheme::SingleType;
    expected.generalists = 6;
    assert_eq!(load_config("single-type.toml"), expected);
}

#[test]
fn obstacles_toml_uses_a_map_relative_to_its_directory() {
    let p = load_config("obstacles.toml");
    assert_eq!(p.gatherer_queue, 10);
    assert_eq!((p.grid_width, p.grid_height), (100, 100));
    let Obstacles::Map { name, blocked } = &p.obstacles else {
        panic!("{:?}", p.obstacles)
    };
    assert_eq!(name, "maps/warehouse.map");
    assert_eq!(blocked.len(), 100 * 100);
    assert!(blocked.iter().any(|b| *b));
    // Everything else is the paper's.
    let mut rest = p.clone();
    rest.obstacles = Obstacles::None;
    rest.gatherer_queue = 4;
    assert_eq!(rest, Params::paper());
}

#[test]
fn every_example_map_parses_is_connected_and_loads_as_grid_map() {
    let mut maps: Vec<PathBuf> = fs::read_dir(config_dir().join("maps"))
        .expect("config/maps")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "map"))
        .collect();
    maps.sort();
    assert!(maps.len() >= 2, "{maps:?}");
    for path in maps {
        let text = fs::read_to_string(&path).expect("map");
        let map = parse_movingai(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (free, reached) = flood_fill(map.width as usize, map.height as usize, &map.blocked);
        assert_eq!(
            reached,
            free,
            "{}: free tiles are not connected",
            path.display()
        );
        assert!(free > 50, "{}", path.display());
        // A free tile on the border, for `agents.start = "border"`.
        let (w, h) = (map.width as usize, map.height as usize);
        assert!(
            (0..w).any(|x| !map.blocked[x]),
            "{}: no free tile on the top row",
            path.display()
        );
        assert!((0..h).any(|y| !map.blocked[y * w]), "{}", path.display());
        let name = format!("maps/{}", path.file_name().expect("name").to_string_lossy());
        let p = parse(&format!("[grid]\nmap = {name:?}\n"), &config_dir(), &[])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((p.grid_width, p.grid_height), (map.width, map.height));
    }
}

/// (free tiles, free tiles reached from the first free one with 4-neighbour moves)
fn flood_fill(w: usize, h: usize, blocked: &[bool]) -> (usize, usize) {
    let free = blocked.iter().filter(|b| !**b).count();
    let Some(start) = blocked.iter().position(|b| !b) else {
        return (0, 0);
    };
    let mut seen = vec![false; blocked.len()];
    let mut stack = vec![start];
    seen[start] = true;
    let mut reached = 0;
    while let Some(t) = stack.pop() {
        reached += 1;
        let (x, y) = (t % w, t / w);
        let mut next = Vec::new();
        if x > 0 {
            next.push(t - 1);
        }
        if x + 1 < w {
            next.push(t + 1);
        }
        if y > 0 {
            next.push(t - w);
        }
        if y + 1 < h {
            next.push(t + w);
        }
        for n in next {
            if !blocked[n] && !seen[n] {
                seen[n] = true;
                stack.push(n);
            }
        }
    }
    (free, reached)
}

#[test]
fn defaults_in_keys_are_the_papers() {
    // Setting every key to its documented default changes nothing. Four defaults are not values:
    // `grid.map` (none), `agents.generalists` (hunters + gatherers), `comms.range` (unlimited)
    // and `comms.timeout` (the latencies + 1).
    let mut overrides = Vec::new();
    let mut not_values = Vec::new();
    for k in keys() {
        if k.default.parse::<toml::Value>().is_ok() {
            overrides.push(format!("{}={}", k.name, k.default));
        } else {
            not_values.push(k.name);
        }
    }
    assert_eq!(
        not_values,
        [
            "grid.map",
            "agents.generalists",
            "comms.range",
            "comms.timeout"
        ]
    );
    assert_eq!(
        parse("", Path::new("."), &overrides).expect("defaults"),
        Params::paper()
    );
    assert_eq!(
        parse("", Path::new("."), &[]).expect("empty config"),
        Params::paper()
    );
    // The runtime's documented defaults are `Runtime::default()`.
    let mission = parse_mission("", Path::new("."), &overrides).expect("defaults");
    assert_eq!(mission.runtime, Runtime::default());
    assert_eq!(
        parse_mission("", Path::new("."), &[])
            .expect("empty config")
            .runtime,
        Runtime::default()
    );
}

#[test]
fn every_key_has_an_effect() {
    // A valid value other than the default for every key; each must change the parameters.
    let alternatives = [
        ("scheme", "\"single-type\""),
        ("grid.width", "50"),
        ("grid.height", "60"),
        ("grid.map", "\"maps/maze.map\""),
        ("grid.connectivity", "8"),
        ("grid.obstacles", "0.2"),
        ("agents.hunters", "5"),
        ("agents.gatherers", "3"),
        ("allocator", "\"cbba\""),
        ("agents.generalists", "9"),
        ("agents.start", "\"random\""),
        ("agents.speed.hunter", "2"),
        ("agents.speed.gatherer", "3"),
        ("agents.speed.generalist", "4"),
        ("tasks.count", "20"),
        ("mission.iterations", "10"),
        ("mission.seed", "42"),
        ("mission.perpetual", "false"),
        ("reward.hunt", "1"),
        ("reward.gather", "2.5"),
        ("reward.extra", "0"),
        ("hunter.alpha", "0.4"),
        ("hunter.beta", "1"),
        ("hunter.sensing_radius", "1.5"),
        ("hunter.patience", "7"),
        ("hunter.frontier", "\"coordinated\""),
        ("gatherer.alpha", "0"),
        ("gatherer.beta", "10"),
        ("gatherer.queue", "10"),
        ("gatherer.sensing_radius", "0.5"),
        ("gatherer.ordering", "\"greedy\""),
        ("gatherer.cost_model", "\"cumulative\""),
        ("gatherer.idle", "\"toward_board\""),
        ("cost.rho_hunter", "0"),
        ("cost.rho_gatherer", "0.5"),
        ("map.forget_after", "1"),
        ("mission.recovery_window", "0"),
        ("auction.price", "\"first\""),
        ("bargain.order", "\"generous_first\""),
        ("comms.latency_to_hunter", "2"),
        ("comms.latency_to_gatherer", "1"),
        ("comms.loss", "0.1"),
        ("comms.range", "30"),
        ("comms.board", "\"in_range\""),
        ("comms.timeout", "5"),
        ("runtime.phase_deadline_ms", "250"),
        ("runtime.join_timeout_ms", "1"),
        ("runtime.world_timeout_ms", "3600000"),
        ("runtime.spin_us", "50"),
        ("runtime.fuse_phases", "false"),
    ];
    let listed: BTreeSet<&str> = alternatives.iter().map(|(k, _)| *k).collect();
    let known: BTreeSet<&str> = keys().iter().map(|k| k.name).collect();
    assert_eq!(listed, known, "the alternatives must cover every key");
    for (key, value) in alternatives {
        let m = parse_mission("", &config_dir(), &[format!("{key}={value}")])
            .unwrap_or_else(|e| panic!("{key}: {e}"));
        if key.starts_with("runtime.") {
            // The runtime's keys change how processes wait, never the model's parameters.
            assert_eq!(
                m.params,
                Params::paper(),
                "{key} = {value} changes the model"
            );
            assert_ne!(
                m.runtime,
                Runtime::default(),
                "{key} = {value} has no effect"
            );
        } else {
            assert_ne!(m.params, Params::paper(), "{key} = {value} has no effect");
            assert_eq!(m.runtime, Runtime::default(), "{key} = {value}");
        }
    }
}
