//! The experiments of SPEC section 11 (E1-E5), of section 12 (E6, the imperfect network) and
//! the allocators' baselines (E8): their names, the cells (config values) they run, the tables
//! they write and the statistics they compute from those tables.

pub mod baselines;
pub mod comms;
pub mod fairness;
pub mod margins;
pub mod queue;
pub mod single_type;

use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use serde::Serialize;

use crate::error::LabError;
use crate::plan::Options;
use crate::table::Table;

/// Significance level of every test.
pub const ALPHA: f64 = 0.05;

/// One experiment of SPEC section 11.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Experiment {
    /// E1: fairness among hunters and among gatherers.
    Fairness,
    /// E2: eta_t over the gatherers' margins.
    MarginsGatherer,
    /// E3: eta_t over the hunters' margins.
    MarginsHunter,
    /// E4: eta_t over the gatherers' queue size.
    Queue,
    /// E5: the scheme against the single-type baseline over rho_h / rho_g.
    SingleType,
    /// E6: eta_t over the negotiation's latency, loss and range (SPEC section 12).
    Comms,
    /// E8: every allocator against the paper's scheme (docs/allocators.md).
    Baselines,
}

/// One setting of an experiment: config keys and values (as `--set` text) for its missions, and
/// the faults they play (as `--fault` text) with the restart policy of every agent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cell {
    pub settings: Vec<(String, String)>,
    pub faults: Vec<String>,
    /// `never`, `on-failure` or `always`; `None`: no faults, nobody restarted.
    pub restart: Option<String>,
}

impl Cell {
    /// The overrides `key=value` of this cell.
    pub fn overrides(&self) -> impl Iterator<Item = String> + '_ {
        self.settings.iter().map(|(k, v)| format!("{k}={v}"))
    }
}

/// The statistics of an experiment, as its JSON summary holds them.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum Statistics {
    Fairness(Box<fairness::Stats>),
    Margins(Box<margins::Stats>),
    Queue(Box<queue::Stats>),
    SingleType(Box<single_type::Stats>),
    Comms(Box<comms::Stats>),
    Baselines(Box<baselines::Stats>),
}

/// What the statistics need beside the tables.
pub struct Context<'a> {
    /// `--degree`: of the E2/E3 surface fit.
    pub degree: u32,
    /// `--d0`: E4's improvement D0 as a fraction of mu_1.
    pub d0: f64,
    /// The experiment's config before its cells' values (JSON of `Params`).
    pub base: &'a serde_json::Value,
    /// E8's levels (`None`: every level).
    pub baselines: Option<&'a baselines::Choice>,
}

impl Experiment {
    /// The paper's five (`all`, and the claims of `report.md`).
    pub const ALL: [Experiment; 5] = [
        Experiment::Fairness,
        Experiment::MarginsGatherer,
        Experiment::MarginsHunter,
        Experiment::Queue,
        Experiment::SingleType,
    ];

    /// Every experiment, the paper's five first.
    pub const EVERY: [Experiment; 7] = [
        Experiment::Fairness,
        Experiment::MarginsGatherer,
        Experiment::MarginsHunter,
        Experiment::Queue,
        Experiment::SingleType,
        Experiment::Comms,
        Experiment::Baselines,
    ];

    /// The command-line name, also the stem of its files.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Fairness => "fairness",
            Experiment::MarginsGatherer => "margins-gatherer",
            Experiment::MarginsHunter => "margins-hunter",
            Experiment::Queue => "queue",
            Experiment::SingleType => "single-type",
            Experiment::Comms => "comms",
            Experiment::Baselines => "baselines",
        }
    }

    /// SPEC section 11's id.
    pub fn id(self) -> &'static str {
        match self {
            Experiment::Fairness => "E1",
            Experiment::MarginsGatherer => "E2",
            Experiment::MarginsHunter => "E3",
            Experiment::Queue => "E4",
            Experiment::SingleType => "E5",
            Experiment::Comms => "E6",
            Experiment::Baselines => "E8",
        }
    }

    /// The experiments a command-line name selects: one, or the paper's five for `all`.
    pub fn select(name: &str) -> Result<Vec<Experiment>, LabError> {
        if name == "all" {
            return Ok(Self::ALL.to_vec());
        }
        Self::EVERY
            .into_iter()
            .find(|e| e.name() == name)
            .map(|e| vec![e])
            .ok_or_else(|| LabError::UnknownExperiment {
                name: name.to_owned(),
                known: Self::EVERY
                    .iter()
                    .map(|e| e.name())
                    .chain(["all", "robustness", "faults", "merge"])
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Whether its seeds are per sweep cell (`--cells`) rather than per setup (`--missions`).
    pub fn is_sweep(self) -> bool {
        matches!(
            self,
            Experiment::MarginsGatherer
                | Experiment::MarginsHunter
                | Experiment::Comms
                | Experiment::Baselines
        )
    }

    /// Whether its missions are watched for the gathered tasks' times (`gathers`).
    pub fn watches(self) -> bool {
        self == Experiment::Baselines
    }

    /// Whether it fits a polynomial surface (`--degree`).
    pub fn has_fit(self) -> bool {
        matches!(
            self,
            Experiment::MarginsGatherer | Experiment::MarginsHunter
        )
    }

    /// The config keys its cells set, which `--set` may not.
    pub fn swept_keys(self) -> &'static [&'static str] {
        match self {
            Experiment::Fairness => &[],
            Experiment::MarginsGatherer => &["gatherer.alpha", "gatherer.beta"],
            Experiment::MarginsHunter => &["hunter.alpha", "hunter.beta"],
            Experiment::Queue => &["gatherer.queue"],
            Experiment::SingleType => &["scheme", "gatherer.queue", "agents.generalists"],
            Experiment::Comms => &comms::KEYS,
            Experiment::Baselines => &baselines::KEYS,
        }
    }

    /// The cells it runs, given the config with the user's overrides and the options (E6's
    /// grid, E8's levels).
    pub fn cells(self, base: &Params, options: &Options) -> Vec<Cell> {
        let grid = options.grid;
        match self {
            Experiment::Fairness => vec![Cell::default()],
            Experiment::MarginsGatherer => margins::GATHERER.cells(),
            Experiment::MarginsHunter => margins::HUNTER.cells(),
            Experiment::Queue => queue::cells(),
            Experiment::SingleType => single_type::cells(base),
            Experiment::Comms => comms::cells(grid),
            Experiment::Baselines => options.baselines.cells().into_iter().map(|c| c.1).collect(),
        }
    }

    /// The names of the tables it writes (`NAME.csv`), the per-mission table first, with the
    /// number of key columns of each.
    pub fn tables(self) -> Vec<(String, usize)> {
        let mut t = vec![(self.name().to_owned(), 2)];
        if self == Experiment::Queue {
            t.push((queue::CONVERGENCE.to_owned(), 3));
        }
        t
    }

    /// Its tables other than the per-mission one, from the reports (cell, seed, report).
    pub fn extra_tables(self, cells: &[Cell], reports: &[(usize, u64, &Report)]) -> Vec<Table> {
        match self {
            Experiment::Queue => vec![queue::convergence_table(cells, reports)],
            _ => Vec::new(),
        }
    }

    /// Its statistics, from its tables (in `tables()` order).
    pub fn summarize(self, tables: &[Table], ctx: &Context<'_>) -> Result<Statistics, LabError> {
        let main = &tables[0];
        Ok(match self {
            Experiment::Fairness => Statistics::Fairness(Box::new(fairness::summarize(main)?)),
            Experiment::MarginsGatherer => {
                Statistics::Margins(Box::new(margins::GATHERER.summarize(main, ctx.degree)?))
            }
            Experiment::MarginsHunter => {
                Statistics::Margins(Box::new(margins::HUNTER.summarize(main, ctx.degree)?))
            }
            Experiment::Queue => {
                Statistics::Queue(Box::new(queue::summarize(main, &tables[1], ctx.d0)?))
            }
            Experiment::SingleType => {
                let rho_g = ctx.base["rho_gatherer"]
                    .as_f64()
                    .ok_or_else(|| LabError::Table {
                        table: "base_config".into(),
                        reason: "no number `rho_gatherer`".into(),
                    })?;
                Statistics::SingleType(Box::new(single_type::summarize(main, rho_g)?))
            }
            Experiment::Comms => Statistics::Comms(Box::new(comms::summarize(main)?)),
            Experiment::Baselines => {
                let all = baselines::Choice::default();
                let choice = ctx.baselines.unwrap_or(&all);
                Statistics::Baselines(Box::new(baselines::summarize(main, choice)?))
            }
        })
    }
}

/// The distinct values of the `cell` column, in order, with their rows.
pub fn cells_of(table: &Table) -> Result<Vec<(u64, Vec<usize>)>, LabError> {
    let col = table.column("cell")?;
    let mut out: Vec<(u64, Vec<usize>)> = Vec::new();
    for r in 0..table.rows.len() {
        let c = table.u64_at(r, col)?;
        match out.last_mut() {
            Some((last, rows)) if *last == c => rows.push(r),
            _ => out.push((c, vec![r])),
        }
    }
    Ok(out)
}
