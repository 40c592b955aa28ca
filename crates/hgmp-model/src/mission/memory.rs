//! How much memory a mission needs, from its parameters alone, so that a mission too big for
//! the machine is refused before it starts instead of exhausting memory half-way.
//!
//! The estimate counts the structures whose size grows with the grid, the teams or the
//! mission's length, by who holds them (`Params::memory_estimate`):
//!
//! | holder | structure | bytes |
//! |---|---|---|
//! | every process | the grid (`Grid::blocked`), the map's blocked tiles in each `Params` copy | T (+ 3 T with a map) |
//! | | while the grid is built with obstacles: the mask, region labels, BFS queue, new mask | 10 T, freed |
//! | world | its known map (`KnownMap`), `task_at` | 8 T |
//! | | while it is built: the free tiles, start tiles and pool; a respawn's candidates | 16 T, freed |
//! | | tasks (initial plus at most one spawned per gather), agent bodies, board | `size_of` each |
//! | each hunter, generalist | known map 4 T; searcher: distances 8 T, marks and first steps 8 T, BFS queue 4 T (8-connected: Dijkstra marks and heap 20 T instead of the queue; the 4-connected frontier search touches only the marks and a queue of tiles with their first steps, 12 T, counted as 20 T) | 24 T (40 T) |
//! | | with rim frontiers, rim marks beside the known map | + 4 T |
//! | | in one process, the explorers share one known map and searcher (`team_map.rs`), with a frontier field: distances 8 T, labels 4 T, known and settled marks 2 T, queue 4 T (8-connected: heap 16 T) | once: 24 T + 18 T (40 T + 30 T) |
//! | | where the world publishes a frontier field (multi-process): the sightings kept instead of a map while it answers (`sightings.rs`), 4 T per role in the team | 8 T (4 T single-type) |
//! | each gatherer (a map or obstacles) | searcher 12 T (28 T); a distance field of 8 T per target: its plan and every task on the board, at most `gatherer.queue` + min(hunters, tasks) | |
//! | each generalist (a map or obstacles) | as a gatherer, with at most 2 fields | |
//! | the multi-process world, with a perfect network and at least `SHARED_FIELD_MIN` explorers | the team's known map 4 T, its frontier field 18 T (30 T), the field's file in /dev/shm: two slots of distances and labels, 24 T | 46 T (58 T) |
//! | the report | `eta_t_per_tick`, the digest lines and the JSON report: 128 bytes per tick | |
//!
//! with T the tiles of the grid. On an open grid distances are closed-form: gatherers hold no
//! searcher and no field. Vectors that grow are counted at twice their length (capacity
//! doubling). Buffers allocated but never touched (a 4-connected searcher's heap) cost no
//! memory and are not counted; touched ones are, even where a search rarely reaches the whole
//! grid, so an estimate errs on the side of more.
//!
//! The multi-process runtime runs the same structures in separate processes, each with its
//! own grid and a fixed cost of its own ([`PROCESS_BYTES`]), plus iceoryx2's shared memory
//! ([`SHARED_BYTES_PER_AGENT`]).
//!
//! Measured against the peak resident memory (VmHWM) of in-process missions in
//! `bin/hgmp/tests/inputs.rs` (`the_memory_estimate_is_within_twice_the_peak`): the estimate is
//! above the peak and below twice it (512 x 512 open, 16 hunters, 8 gatherers, 200 ticks: 16.7
//! MiB measured, 19.0 MiB estimated; 192 x 192 with 10 % obstacles, 32 hunters, 4 gatherers:
//! 31.3 MiB, 50.1 MiB; before the explorers shared their map, 69 and 59 MiB; the figures
//! below were measured before that too). The bound on cached distance fields is reached when the board is crowded
//! (256 x 256, obstacles, 64 hunters, 2 gatherers: 120 MiB measured, 174 MiB estimated); with few
//! waiting hunters a gatherer holds fewer, and the estimate can be 3.5 times the peak (512 x 512
//! with obstacles, 16 hunters, 8 gatherers: 130 MiB, 450 MiB). Multi-process missions, as the
//! sum of their processes' `Pss`: paper 42 MiB, estimate 51 MiB; 48 agents 239 MiB, 322 MiB;
//! 512 x 512 with 24 agents 174 MiB, 271 MiB.

use crate::agents::gatherer::Gatherer;
use crate::agents::generalist::Generalist;
use crate::agents::hunter::Hunter;
use crate::ground::grid::Connectivity;
use crate::ground::messages::Announcement;
use crate::ground::params::{FrontierKind, Obstacles, Params, PlanOrdering, Scheme};
use crate::maps::known_map::Discs;
use crate::mission::metrics::AgentReport;
use crate::mission::world::{BODY_BYTES, TaskRecord};
use std::mem::size_of;

/// The memory of one `hgmp` process before its mission's structures: code, the allocator,
/// iceoryx2's node and its share of the shared memory (measured as the proportional set size,
/// `Pss` of /proc/PID/smaps_rollup, of every process of running multi-process missions on a
/// 100 x 100 grid, debug build: 42 MiB for the paper's 8 processes, 239 MiB for 50; 4.8 to
/// 5.3 MiB a process).
pub const PROCESS_BYTES: u64 = 6 << 20;

/// iceoryx2's shared memory (/dev/shm) per agent beyond what [`PROCESS_BYTES`] holds: the
/// observation and board slices grow with the team, and every subscriber maps them. An
/// allowance, not measured apart: the `Pss` measured above already includes the shared pages.
pub const SHARED_BYTES_PER_AGENT: u64 = 256 << 10;

/// Bytes per tick of the report and its per-tick series: `eta_t_per_tick` (8, up to 16 with
/// spare capacity), the digest lines (26, 52), the report's JSON text (up to 24, then copied).
const REPORT_BYTES_PER_TICK: u64 = 128;

/// A mission's memory, by holder (see the module's table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Estimate {
    /// One copy of the grid, the sensing discs and the map's blocked tiles of the `Params`
    /// copies: every process holds its own.
    pub grid: u64,
    /// The extra peak while the grid is built (freed once it is).
    pub grid_build: u64,
    /// The world's structures for the whole mission.
    pub world: u64,
    /// The extra peak while the world is built (freed before the first tick).
    pub world_build: u64,
    /// One hunter's state machine, with a known map and searcher of its own (as in an agent
    /// process).
    pub hunter: u64,
    /// One gatherer's state machine.
    pub gatherer: u64,
    /// One generalist's state machine.
    pub generalist: u64,
    /// The report and its per-tick series, in the process that writes it.
    pub report: u64,
    /// The team: hunters, gatherers, generalists.
    pub team: [u64; 3],
    /// What of `hunter` and `generalist` is the explorer's known map and searcher, which the
    /// explorers of one process share (and its sightings, which it has only in a process of
    /// its own).
    pub explorer: u64,
    /// The one known map, searcher and frontier field the explorers of one process share.
    pub team_map: u64,
    /// The multi-process world's copy of the team's map, its frontier field and the field's
    /// shared-memory file, when it publishes one (`frontier::publishes_field`).
    pub shared_field: u64,
}

impl Estimate {
    /// Every agent's state machine.
    pub fn agents(&self) -> u64 {
        let [h, g, x] = self.team;
        h * self.hunter + g * self.gatherer + x * self.generalist
    }

    /// Every agent's state machine in one process: the explorers share one known map.
    pub fn agents_in_process(&self) -> u64 {
        let [h, _, x] = self.team;
        let shared = if h + x > 0 { self.team_map } else { 0 };
        self.agents() - (h + x) * self.explorer + shared
    }

    /// Number of agents.
    pub fn agent_count(&self) -> u64 {
        self.team.iter().sum()
    }

    /// Everything in one process (`--transport inproc`, each mission of an experiment): one
    /// grid, the world, every agent, the report.
    pub fn in_process(&self) -> u64 {
        PROCESS_BYTES
            + self.grid
            + self.report
            + self
                .grid_build
                .max(self.world + self.world_build)
                .max(self.world + self.agents_in_process())
    }

    /// The world process of the multi-process runtime.
    pub fn world_process(&self) -> u64 {
        PROCESS_BYTES
            + self.grid
            + self
                .grid_build
                .max(self.world + self.shared_field + self.world_build.max(self.report))
    }

    /// One agent process of `bytes` (`hunter`, `gatherer` or `generalist`).
    pub fn agent_process(&self, bytes: u64) -> u64 {
        PROCESS_BYTES + self.grid + self.grid_build.max(bytes)
    }

    /// The multi-process runtime: the launcher (which reads the report), the world process,
    /// one process per agent, and the shared memory between them.
    pub fn processes(&self) -> u64 {
        let [h, g, x] = self.team;
        let launcher = PROCESS_BYTES + self.grid + self.report;
        launcher
            + self.world_process()
            + h * self.agent_process(self.hunter)
            + g * self.agent_process(self.gatherer)
            + x * self.agent_process(self.generalist)
            + self.agent_count() * SHARED_BYTES_PER_AGENT
    }
}

impl Params {
    /// How much memory this mission needs (module [`memory`](self)): a pure function of the
    /// parameters, cheap to compute however large the mission.
    pub fn memory_estimate(&self) -> Estimate {
        let t = u64::from(self.grid_width) * u64::from(self.grid_height);
        let eight = self.connectivity == Connectivity::Eight;
        let open = matches!(self.obstacles, Obstacles::None);
        let (hunters, gatherers, generalists) = match self.scheme {
            Scheme::HunterGatherer => (u64::from(self.hunters), u64::from(self.gatherers), 0),
            Scheme::SingleType => (0, 0, u64::from(self.generalists)),
        };
        let map_copies = if matches!(self.obstacles, Obstacles::Map { .. }) {
            3 * t
        } else {
            0
        };
        let disc = |r: f64| {
            let side = 2 * r.ceil().max(0.0) as u64 + 1;
            side * side * 8
        };
        let discs = size_of::<Discs>() as u64
            + 2 * disc(self.hunter_sensing_radius)
            + disc(self.gatherer_sensing_radius);
        let grid = t + map_copies + discs;
        let grid_build = if open { 0 } else { 10 * t };

        // At most one task spawns per gather, and an agent gathers at most one task per step.
        let (collectors, speed) = match self.scheme {
            Scheme::HunterGatherer => (gatherers, self.speed_gatherer),
            Scheme::SingleType => (generalists, self.speed_generalist),
        };
        let gathers = u64::from(self.iterations) * collectors * u64::from(speed);
        let tasks = 2 * (u64::from(self.tasks) + gathers) * size_of::<TaskRecord>() as u64;
        let agents = hunters + gatherers + generalists;
        let world =
            8 * t + tasks + agents * BODY_BYTES as u64 + hunters * size_of::<Announcement>() as u64;
        let world_build = 16 * t;

        // Rim marks: a second stamp a tile.
        let known = if self.hunter_frontier_kind == FrontierKind::Rim {
            8 * t
        } else {
            4 * t
        };
        // Distances are touched at once (filled with infinity), the rest as searches reach.
        let queue_or_heap = if eight { 20 * t } else { 4 * t };
        let nearest = 8 * t + 8 * t + queue_or_heap;
        let field = 8 * t;
        let distances = |fields: u64| {
            if open {
                0
            } else {
                8 * t + queue_or_heap + fields * field
            }
        };
        // An explorer's sightings where the world publishes a field (never in one process).
        let roles = [hunters, gatherers, generalists]
            .iter()
            .filter(|&&n| n > 0)
            .count() as u64;
        let field_on = crate::maps::frontier::publishes_field(self);
        let sightings = if field_on { 4 * t * roles } else { 0 };
        let explorer = known + nearest + sightings;
        let hunter = size_of::<Hunter>() as u64 + explorer;
        let frontier_field = if eight { 30 * t } else { 18 * t };
        let board = u64::from(self.tasks).min(hunters);
        let queue = u64::from(self.gatherer_queue);
        let held_karp = match self.gatherer_ordering {
            PlanOrdering::Optimal => (queue + 1) * (1 << (queue + 1)) * 8,
            PlanOrdering::Greedy => 0,
        };
        let gatherer = size_of::<Gatherer>() as u64 + distances(queue + board) + held_karp;
        let generalist = size_of::<Generalist>() as u64 + explorer + distances(2);
        let report = u64::from(self.iterations) * REPORT_BYTES_PER_TICK
            + 2 * agents * size_of::<AgentReport>() as u64;
        Estimate {
            grid,
            grid_build,
            world,
            world_build,
            hunter,
            gatherer,
            generalist,
            report,
            team: [hunters, gatherers, generalists],
            explorer,
            team_map: known + nearest + frontier_field,
            shared_field: if field_on {
                known + frontier_field + 24 * t
            } else {
                0
            },
        }
    }
}

/// `n` bytes for people: `512 bytes`, `1 MiB`, `1.5 GiB` (binary units, one decimal unless
/// exact).
pub fn show_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["KiB", "MiB", "GiB", "TiB", "PiB"];
    if n < 1024 {
        return format!("{n} bytes");
    }
    let mut unit = 0;
    let mut scale = 1024u64;
    while unit + 1 < UNITS.len() && n / scale >= 1024 {
        unit += 1;
        scale *= 1024;
    }
    if n.is_multiple_of(scale) {
        format!("{} {}", n / scale, UNITS[unit])
    } else {
        format!("{:.1} {}", n as f64 / scale as f64, UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_well() {
        assert_eq!(show_bytes(0), "0 bytes");
        assert_eq!(show_bytes(1023), "1023 bytes");
        assert_eq!(show_bytes(1 << 20), "1 MiB");
        assert_eq!(show_bytes(3 << 29), "1.5 GiB");
        assert_eq!(show_bytes(8 << 30), "8 GiB");
        assert_eq!(show_bytes(33_570_816), "32.0 MiB");
    }

    #[test]
    fn the_estimate_grows_with_what_the_mission_holds() {
        let paper = Params::paper();
        let e = paper.memory_estimate();
        // 100 x 100, open: hunters hold a known map and a searcher (24 bytes a tile each);
        // gatherers no field.
        assert_eq!(e.team, [4, 2, 0]);
        assert!(
            e.hunter >= 24 * 10_000 && e.hunter < 24 * 10_000 + 4096,
            "{e:?}"
        );
        assert!(e.gatherer < 1 << 20, "{e:?}");
        assert!(e.in_process() < 16 << 20, "{}", show_bytes(e.in_process()));
        assert!(e.processes() > 8 * PROCESS_BYTES);
        assert!(e.processes() < 64 << 20, "{}", show_bytes(e.processes()));

        let mut big = paper.clone();
        (big.grid_width, big.grid_height) = (4096, 4096);
        (big.hunters, big.gatherers, big.tasks) = (1024, 1024, 100_000);
        let b = big.memory_estimate();
        // 1024 hunter processes of 24 bytes a tile, 2^24 tiles: 384 GiB; in one process their
        // explorers share one map, searcher and frontier field of 42 bytes a tile.
        assert!(b.processes() > 384 << 30, "{}", show_bytes(b.processes()));
        assert!(b.in_process() > 42 << 24, "{}", show_bytes(b.in_process()));
        assert!(b.in_process() < 2 << 30, "{}", show_bytes(b.in_process()));

        // Obstacles: every gatherer caches distance fields, more with a longer plan.
        let mut walls = paper.clone();
        walls.obstacles = Obstacles::Random { density: 0.2 };
        let w = walls.memory_estimate();
        assert!(w.gatherer > (4 + 4) * 8 * 10_000, "{w:?}");
        walls.gatherer_queue = 8;
        assert!(walls.memory_estimate().gatherer > w.gatherer);
        walls.iterations *= 10;
        assert!(walls.memory_estimate().report > w.report);
    }
}
