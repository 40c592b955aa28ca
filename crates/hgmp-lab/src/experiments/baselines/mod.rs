//! `baselines` (issue 25): every allocator against the paper's scheme on the same seeds, on the
//! paper's world and the obstacles map, over four networks and with or without faults. The
//! cells are allocator x map x faults x network; the statistics are each cell's means and, per
//! (map, faults, network), each allocator's paired difference from `hunter-gatherer`.

mod markdown;
mod summary;

use serde::{Deserialize, Serialize};

pub use markdown::markdown;
pub use summary::{CellStats, Mean, Paired, Stats, summarize};

use crate::error::LabError;
use crate::experiments::Cell;

/// The allocator every other one is compared with.
pub const REFERENCE: &str = "hunter-gatherer";

/// The built-in allocators (docs/allocators.md), the paper's scheme first.
pub const ALLOCATORS: [&str; 5] = [REFERENCE, "greedy", "ssi", "cbba", "central"];

/// A named value of one dimension: its overrides on top of the user's config.
pub type Level = (&'static str, &'static [&'static str]);

/// The maps: the config's grid as given, and config/obstacles.toml's warehouse (resolved against
/// the config file's folder, so `--config config/paper.toml` finds it).
pub const MAPS: [Level; 2] = [
    ("paper", &[]),
    ("obstacles", &["grid.map=maps/warehouse.map"]),
];

/// The paper's network: every message arrives in the phase it is sent in.
pub const PERFECT: &str = "perfect";

/// The networks of SPEC section 12, the perfect one first (a finite range, however large, is
/// another mission: the negotiation then runs with timeouts). Messages are counted on every one.
pub const NETWORKS: [Level; 4] = [
    (PERFECT, &[]),
    (
        "latency-2",
        &["comms.latency_to_hunter=2", "comms.latency_to_gatherer=2"],
    ),
    ("loss-0.2", &["comms.loss=0.2"]),
    ("range-30", &["comms.range=30"]),
];

/// A fault schedule: its name, the faults its missions play in-process (`--fault` text, drawn
/// from each mission's seed) and the restart policy of every agent (`[restart] policy`).
pub type Schedule = (&'static str, &'static [&'static str], &'static str);

/// The fault schedules: none, and a random agent killed every 100 ticks (from tick 100),
/// restarted at the next tick with a fresh state (at most 5 restarts per agent).
pub const FAULTS: [Schedule; 2] = [
    ("none", &[], "never"),
    ("kill-100", &["kill random every=100"], "on-failure"),
];

/// The keys the cells set, which `--set` may not.
pub const KEYS: [&str; 6] = [
    "allocator",
    "grid.map",
    "comms.range",
    "comms.loss",
    "comms.latency_to_hunter",
    "comms.latency_to_gatherer",
];

/// Which levels of each dimension a run has (`--allocators`, `--maps`, `--networks`,
/// `--faults`); recorded in the summary, so shards must agree on it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Choice {
    pub allocators: Vec<String>,
    pub maps: Vec<String>,
    pub networks: Vec<String>,
    pub faults: Vec<String>,
}

impl Default for Choice {
    fn default() -> Self {
        let names = |l: &[Level]| l.iter().map(|l| l.0.to_owned()).collect();
        Choice {
            allocators: ALLOCATORS.iter().map(|a| a.to_string()).collect(),
            maps: names(&MAPS),
            networks: names(&NETWORKS),
            faults: FAULTS.iter().map(|f| f.0.to_owned()).collect(),
        }
    }
}

/// One cell's levels.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Labels {
    pub allocator: String,
    pub map: String,
    pub faults: String,
    pub network: String,
}

fn check(flag: &str, given: &[String], known: &[&str]) -> Result<(), LabError> {
    if given.is_empty() {
        return Err(LabError::BadOption(format!("{flag}: name at least one")));
    }
    for (i, g) in given.iter().enumerate() {
        if !known.contains(&g.as_str()) {
            return Err(LabError::BadOption(format!(
                "{flag}: no `{g}` (known: {})",
                known.join(", ")
            )));
        }
        if given[..i].contains(g) {
            return Err(LabError::BadOption(format!("{flag}: `{g}` given twice")));
        }
    }
    Ok(())
}

fn level(levels: &[Level], name: &str) -> &'static [&'static str] {
    levels.iter().find(|l| l.0 == name).map_or(&[], |l| l.1)
}

impl Choice {
    /// A choice of the given names (empty: every level of that dimension), checked.
    pub fn new(
        allocators: &[String],
        maps: &[String],
        networks: &[String],
        faults: &[String],
    ) -> Result<Choice, LabError> {
        let all = Choice::default();
        let or_all = |given: &[String], all: Vec<String>| {
            if given.is_empty() {
                all
            } else {
                given.to_vec()
            }
        };
        let c = Choice {
            allocators: or_all(allocators, all.allocators),
            maps: or_all(maps, all.maps),
            networks: or_all(networks, all.networks),
            faults: or_all(faults, all.faults),
        };
        let names = |l: &[Level]| l.iter().map(|l| l.0).collect::<Vec<_>>();
        check("--allocators", &c.allocators, &ALLOCATORS)?;
        check("--maps", &c.maps, &names(&MAPS))?;
        check("--networks", &c.networks, &names(&NETWORKS))?;
        let schedules = FAULTS.iter().map(|f| f.0).collect::<Vec<_>>();
        check("--faults", &c.faults, &schedules)?;
        Ok(c)
    }

    /// The cells in order: map, then faults, then network, then allocator (so that the
    /// allocators of one setting are neighbours).
    pub fn cells(&self) -> Vec<(Labels, Cell)> {
        let mut out = Vec::new();
        for map in &self.maps {
            for faults in &self.faults {
                for network in &self.networks {
                    for allocator in &self.allocators {
                        let mut settings = vec![("allocator".to_owned(), allocator.clone())];
                        let levels = [level(&MAPS, map), level(&NETWORKS, network)];
                        for o in levels.iter().flat_map(|l| l.iter()) {
                            let (k, v) = o.split_once('=').expect("KEY=VALUE");
                            settings.push((k.to_owned(), v.to_owned()));
                        }
                        let labels = Labels {
                            allocator: allocator.clone(),
                            map: map.clone(),
                            faults: faults.clone(),
                            network: network.clone(),
                        };
                        let schedule = FAULTS.iter().find(|f| f.0 == faults);
                        let cell = Cell {
                            settings,
                            faults: schedule.map_or(Vec::new(), |f| {
                                f.1.iter().map(|t| t.to_string()).collect()
                            }),
                            restart: schedule.filter(|f| !f.1.is_empty()).map(|f| f.2.to_owned()),
                        };
                        out.push((labels, cell));
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_covers_every_level_in_order() {
        let c = Choice::default().cells();
        assert_eq!(c.len(), 5 * 2 * 4 * FAULTS.len());
        assert_eq!(c[0].0.allocator, REFERENCE);
        assert_eq!(c[1].0.allocator, "greedy");
        assert_eq!(c[5].0.network, "latency-2");
        assert!(c[0].1.faults.is_empty() && c[0].1.restart.is_none());
        let killed = c.iter().find(|c| c.0.faults == "kill-100").unwrap();
        assert_eq!(killed.1.faults, ["kill random every=100"]);
        assert_eq!(killed.1.restart.as_deref(), Some("on-failure"));
        assert_eq!(
            c[0].1.overrides().collect::<Vec<_>>(),
            ["allocator=hunter-gatherer"]
        );
        let last = &c[c.len() - 1];
        assert_eq!(last.0.map, "obstacles");
        assert_eq!(
            last.1.overrides().collect::<Vec<_>>(),
            [
                "allocator=central",
                "grid.map=maps/warehouse.map",
                "comms.range=30"
            ]
        );
        for (_, cell) in &c {
            for (k, _) in &cell.settings {
                assert!(KEYS.contains(&k.as_str()), "{k} is not in KEYS");
            }
        }
    }

    #[test]
    fn a_choice_names_known_levels_once() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let c = Choice::new(&[], &s(&["paper"]), &s(&["perfect", "loss-0.2"]), &[]).unwrap();
        assert_eq!(c.cells().len(), 5 * 2 * FAULTS.len());
        assert!(Choice::new(&s(&["auction"]), &[], &[], &[]).is_err());
        assert!(Choice::new(&[], &s(&["paper", "paper"]), &[], &[]).is_err());
        let e = Choice::new(&[], &[], &s(&["latency-3"]), &[]).unwrap_err();
        assert!(e.to_string().contains("latency-2"), "{e}");
    }
}
