//! Overrides and rules that are accepted: what each produces in `Params`.

use std::path::{Path, PathBuf};

use hgmp_config::{Runtime, load, parse, parse_mission};
use hgmp_model::params::{AuctionPrice, Connectivity, Obstacles, Params, PlanOrdering, Scheme};

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config")
}

fn with(text: &str, overrides: &[&str]) -> Params {
    let overrides: Vec<String> = overrides.iter().map(|s| (*s).to_owned()).collect();
    parse(text, &config_dir(), &overrides).unwrap_or_else(|e| panic!("{text:?} {overrides:?}: {e}"))
}

#[test]
fn the_examples_of_the_brief() {
    let p = with(
        "",
        &[
            "gatherer.queue=10",
            "auction.price=first",
            "hunter.alpha=0.4",
            "mission.perpetual=false",
        ],
    );
    let mut expected = Params::paper();
    expected.gatherer_queue = 10;
    expected.auction_price = AuctionPrice::First;
    expected.hunter_margins.alpha = 0.4;
    expected.perpetual = false;
    assert_eq!(p, expected);
}

#[test]
fn values_are_toml_or_strings() {
    assert_eq!(
        with("", &["auction.price=\"first\""]).auction_price,
        AuctionPrice::First
    );
    assert_eq!(with("", &["hunter.beta=1"]).hunter_margins.beta, 1.0);
    assert_eq!(with("", &[" mission.seed = 1_000 "]).seed, 1000);
    assert_eq!(
        with("", &["mission.seed=9223372036854775807"]).seed,
        i64::MAX as u64
    );
}

#[test]
fn overrides_beat_the_file_and_later_ones_win() {
    let p = with(
        "[gatherer]\nqueue = 2\n",
        &["gatherer.queue=3", "gatherer.queue=5"],
    );
    assert_eq!(p.gatherer_queue, 5);
    // An override may create a section the file does not have, or add to one it has.
    let p = with(
        "[agents]\nhunters = 3\n",
        &["agents.speed.hunter=2", "agents.gatherers=5"],
    );
    assert_eq!((p.hunters, p.gatherers, p.speed_hunter), (3, 5, 2));
    // The baseline's default head count follows the team.
    assert_eq!(p.generalists, 8);
}

#[test]
fn a_longer_queue_with_greedy_ordering() {
    let p = with("", &["gatherer.ordering=greedy", "gatherer.queue=64"]);
    assert_eq!(
        (p.gatherer_ordering, p.gatherer_queue),
        (PlanOrdering::Greedy, 64)
    );
}

#[test]
fn single_type_may_have_no_hunters_or_gatherers() {
    let p = with(
        "scheme = \"single-type\"\n[agents]\nhunters = 0\ngatherers = 0\ngeneralists = 2\n",
        &[],
    );
    assert_eq!(
        (p.scheme, p.hunters, p.gatherers, p.generalists),
        (Scheme::SingleType, 0, 0, 2)
    );
    assert_eq!(p.agent_count(), 2);
}

#[test]
fn grid_keys() {
    let p = with(
        "[grid]\nwidth = 30\nheight = 20\nconnectivity = 8\nobstacles = 0.25\n",
        &[],
    );
    assert_eq!(
        (p.grid_width, p.grid_height, p.connectivity),
        (30, 20, Connectivity::Eight)
    );
    assert_eq!(p.obstacles, Obstacles::Random { density: 0.25 });
    assert_eq!(
        with("[grid]\nobstacles = 0\n", &[]).obstacles,
        Obstacles::None
    );
    // 2 x 1 is the smallest grid; one task leaves one free tile.
    let p = with("[grid]\nwidth = 2\nheight = 1\n[tasks]\ncount = 1\n", &[]);
    assert_eq!((p.grid_width, p.grid_height, p.tasks), (2, 1, 1));
    // With random obstacles the bound is the expected free tiles: 10 x 10 x 0.5 = 50.
    assert_eq!(
        with(
            "[grid]\nwidth = 10\nheight = 10\nobstacles = 0.5\n[tasks]\ncount = 49\n",
            &[]
        )
        .tasks,
        49
    );
}

#[test]
fn a_map_with_matching_size_and_zero_obstacles_is_fine() {
    let p = with(
        "[grid]\nmap = \"maps/rooms.map\"\nwidth = 64\nheight = 64\nobstacles = 0.0\n",
        &[],
    );
    assert_eq!((p.grid_width, p.grid_height), (64, 64));
    assert!(matches!(&p.obstacles, Obstacles::Map { name, .. } if name == "maps/rooms.map"));
}

#[test]
fn a_map_from_an_override_is_relative_to_the_config_file() {
    let p = load(
        &config_dir().join("obstacles.toml"),
        &["grid.map=maps/maze.map".to_owned()],
    )
    .expect("maze");
    assert_eq!((p.grid_width, p.grid_height), (48, 48));
    let Obstacles::Map { name, blocked } = &p.obstacles else {
        panic!("{:?}", p.obstacles)
    };
    assert_eq!(name, "maps/maze.map");
    // The maze's walls: the first tile of the second row is free (the corridor), the second not.
    assert_eq!((blocked[48], blocked[49]), (false, true));
    // paper.toml writes out width and height, so a map of another size needs them too.
    let e = load(
        &config_dir().join("paper.toml"),
        &["grid.map=maps/maze.map".to_owned()],
    )
    .expect_err("size");
    let message = e.to_string();
    assert!(
        message.starts_with(
            "override `grid.map=maps/maze.map`: `grid.width` = 100 differs from the map"
        ),
        "{message}"
    );
    let overrides = ["grid.map=maps/maze.map", "grid.width=48", "grid.height=48"].map(String::from);
    assert_eq!(
        load(&config_dir().join("paper.toml"), &overrides)
            .expect("sized")
            .grid_width,
        48
    );
}

#[test]
fn an_absolute_map_path_is_used_as_it_is() {
    let path = config_dir().join("maps/warehouse.map");
    let path = path.canonicalize().expect("warehouse.map");
    let p = parse(
        "",
        Path::new("/nonexistent"),
        &[format!("grid.map={}", path.display())],
    )
    .expect("absolute");
    assert_eq!((p.grid_width, p.grid_height), (100, 100));
}

#[test]
fn runtime_defaults_and_overrides_come_through_parse_mission() {
    let d = Runtime::default();
    assert_eq!(
        d,
        Runtime {
            phase_deadline_ms: 5000,
            join_timeout_ms: 20_000,
            world_timeout_ms: 10_000,
            spin_us: 0,
            fuse_phases: true,
        }
    );
    let m = parse_mission("", &config_dir(), &[]).expect("empty");
    assert_eq!((m.params, m.runtime), (Params::paper(), d));

    let m = parse_mission(
        "[runtime]\njoin_timeout_ms = 3000\nphase_deadline_ms = 1000\n",
        &config_dir(),
        &["runtime.phase_deadline_ms=250".to_owned()],
    )
    .expect("override");
    assert_eq!(
        m.runtime,
        Runtime {
            phase_deadline_ms: 250,
            join_timeout_ms: 3000,
            ..d
        }
    );
    // The runtime is not part of the model: `parse` gives the same parameters either way.
    assert_eq!(m.params, Params::paper());
    let both = ["runtime.spin_us=1000000", "gatherer.queue=7"].map(String::from);
    assert_eq!(
        parse("", &config_dir(), &both).expect("params"),
        parse_mission("", &config_dir(), &both)
            .expect("mission")
            .params
    );
    let m = parse_mission("", &config_dir(), &both).expect("mission");
    assert_eq!((m.runtime.spin_us, m.params.gatherer_queue), (1_000_000, 7));
    // The ends of the ranges are allowed.
    let ends = [
        "runtime.phase_deadline_ms=1",
        "runtime.join_timeout_ms=3600000",
        "runtime.world_timeout_ms=3_600_000",
        "runtime.spin_us=0",
        "runtime.fuse_phases=false",
    ]
    .map(String::from);
    let m = parse_mission("", &config_dir(), &ends).expect("ends");
    assert_eq!(
        m.runtime,
        Runtime {
            phase_deadline_ms: 1,
            join_timeout_ms: 3_600_000,
            world_timeout_ms: 3_600_000,
            spin_us: 0,
            fuse_phases: false,
        }
    );
}
