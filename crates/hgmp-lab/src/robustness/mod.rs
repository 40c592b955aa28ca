//! `hgmp experiment robustness`: the claims of `report.md` under each alternative reading of
//! SPEC.md, one at a time. Each variant is the user's config with one knob set to another of its
//! values (or one imperfect network of SPEC section 12); the five paper experiments run under
//! each, and the claims they test make a matrix claim x variant. Not for exploring combinations:
//! every variant differs from the config as given in one reading only.

mod matrix;

use std::path::PathBuf;

use hgmp_model::params::{
    AuctionPrice, Connectivity, CostModel, Frontier, IdleBehaviour, OfferOrder, Params,
    PlanOrdering,
};
use serde::{Deserialize, Serialize};

use crate::error::LabError;
use crate::experiments::{Experiment, Statistics};
use crate::output::{self, Files, Outcome};
use crate::plan::{self, Options};
use crate::runner::{self, Exec, Progress};
use crate::seeds::{SeedRange, Shard};

pub use matrix::{Entry, Row};

/// The name of the run's summary, also the folder of its variants' files.
pub const NAME: &str = "robustness";

/// One reading of the SPEC: overrides on top of the user's config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// `as-given`, `KEY=VALUE` for a knob, or the network setting's name.
    pub name: String,
    /// What it changes, for people.
    pub reading: String,
    pub overrides: Vec<String>,
}

/// A knob of SPEC.md with more than one value.
struct Knob {
    key: &'static str,
    values: &'static [&'static str],
    current: fn(&Params) -> &'static str,
    what: &'static str,
}

fn price(p: &Params) -> &'static str {
    match p.auction_price {
        AuctionPrice::Second => "second",
        AuctionPrice::First => "first",
    }
}
fn order(p: &Params) -> &'static str {
    match p.bargain_order {
        OfferOrder::Random => "random",
        OfferOrder::GenerousFirst => "generous_first",
    }
}
fn ordering(p: &Params) -> &'static str {
    match p.gatherer_ordering {
        PlanOrdering::Optimal => "optimal",
        PlanOrdering::Greedy => "greedy",
    }
}
fn cost_model(p: &Params) -> &'static str {
    match p.gatherer_cost_model {
        CostModel::Leg => "leg",
        CostModel::Cumulative => "cumulative",
    }
}
fn idle(p: &Params) -> &'static str {
    match p.gatherer_idle {
        IdleBehaviour::Stay => "stay",
        IdleBehaviour::TowardBoard => "toward_board",
    }
}
fn frontier(p: &Params) -> &'static str {
    match p.hunter_frontier {
        Frontier::Nearest => "nearest",
        Frontier::Coordinated => "coordinated",
    }
}
fn connectivity(p: &Params) -> &'static str {
    match p.connectivity {
        Connectivity::Four => "4",
        Connectivity::Eight => "8",
    }
}

/// SPEC.md's knobs (section 5 first, as the issue lists them), each with all its values.
const KNOBS: [Knob; 7] = [
    Knob {
        key: "auction.price",
        values: &["second", "first"],
        current: price,
        what: "what an auction's winner pays",
    },
    Knob {
        key: "bargain.order",
        values: &["random", "generous_first"],
        current: order,
        what: "the order of a hunter's three offers",
    },
    Knob {
        key: "gatherer.ordering",
        values: &["optimal", "greedy"],
        current: ordering,
        what: "the order of a gatherer's plan",
    },
    Knob {
        key: "gatherer.cost_model",
        values: &["leg", "cumulative"],
        current: cost_model,
        what: "a gatherer's cost of a task",
    },
    Knob {
        key: "gatherer.idle",
        values: &["stay", "toward_board"],
        current: idle,
        what: "what an idle gatherer does",
    },
    Knob {
        key: "hunter.frontier",
        values: &["nearest", "coordinated"],
        current: frontier,
        what: "how a hunter picks its frontier",
    },
    Knob {
        key: "grid.connectivity",
        values: &["4", "8"],
        current: connectivity,
        what: "the moves on the grid",
    },
];

/// The imperfect networks of SPEC section 12: (name, reading, overrides).
const NETWORKS: [(&str, &str, &[&str]); 3] = [
    (
        "latency-1",
        "every negotiation message takes one tick, both ways",
        &["comms.latency_to_hunter=1", "comms.latency_to_gatherer=1"],
    ),
    (
        "loss-0.1",
        "each negotiation message is lost with probability 0.1",
        &["comms.loss=0.1"],
    ),
    // config/reference.toml's [comms] (a test checks that they agree).
    (
        "authors-timing",
        "the authors' code's timing (SPEC section 12): a hunter's message arrives in the same \
         iteration, a gatherer's in the next",
        &["comms.latency_to_hunter=1", "comms.latency_to_gatherer=0"],
    ),
];

/// Readings of several knobs at once: (name, reading, overrides).
const BUNDLES: [(&str, &str, &[&str]); 1] = [
    // config/reference.toml's hunter keys (a test checks that they agree).
    (
        "authors-exploration",
        "the authors' code's hunters (SPEC section 3): frontiers by rings and rims, one \
         patience budget per hunter, off the board after a failed negotiation",
        &[
            "hunter.frontier_search=rings",
            "hunter.frontier_kind=rim",
            "hunter.patience_scope=hunter",
            "board.after_failure=hide",
        ],
    ),
];

/// The variants for a config: the config as given, then each knob at each of its other
/// values, then the imperfect networks and the bundles of knobs.
pub fn variants(base: &Params) -> Vec<Variant> {
    let mut out = vec![Variant {
        name: "as-given".into(),
        reading: "the config as given (with config/paper.toml: the paper's readings)".into(),
        overrides: Vec::new(),
    }];
    for k in &KNOBS {
        let now = (k.current)(base);
        for v in k.values.iter().filter(|v| **v != now) {
            out.push(Variant {
                name: format!("{}={v}", k.key),
                reading: format!("{}: {v} instead of {now}", k.what),
                overrides: vec![format!("{}={v}", k.key)],
            });
        }
    }
    for (name, reading, overrides) in NETWORKS.into_iter().chain(BUNDLES) {
        out.push(Variant {
            name: name.into(),
            reading: reading.into(),
            overrides: overrides.iter().map(|o| o.to_string()).collect(),
        });
    }
    out
}

/// The keys some variant sets, which `--set` may not.
fn varied_keys() -> Vec<&'static str> {
    let mut keys: Vec<&str> = KNOBS.iter().map(|k| k.key).collect();
    for (_, _, o) in NETWORKS.into_iter().chain(BUNDLES) {
        keys.extend(o.iter().map(|o| plan::override_key(o)));
    }
    keys
}

/// What decides a robustness run's results besides the config (and that shards must share).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub config: Option<String>,
    pub overrides: Vec<String>,
    /// Seeds of each setup of E1, E4 and E5, and of each E2/E3 cell.
    pub seeds: SeedRange,
    pub cell_seeds: SeedRange,
    pub degree: u32,
    pub d0: f64,
}

impl Settings {
    fn of(o: &Options) -> Self {
        Settings {
            config: o.config.as_ref().map(|p| p.display().to_string()),
            overrides: o.overrides.clone(),
            seeds: o.seeds,
            cell_seeds: o.cell_seeds,
            degree: o.degree,
            d0: o.d0,
        }
    }
}

#[derive(Serialize)]
struct SummaryOut<'a> {
    experiment: &'static str,
    hgmp_version: &'static str,
    settings: &'a Settings,
    #[serde(skip_serializing_if = "Option::is_none")]
    shard: Option<Shard>,
    variants: &'a [Variant],
    notes: &'static [&'static str],
    #[serde(skip_serializing_if = "Option::is_none")]
    claims: Option<&'a [Row]>,
}

#[derive(Deserialize)]
struct SummaryIn {
    experiment: String,
    hgmp_version: String,
    settings: Settings,
    shard: Option<Shard>,
    variants: Vec<Variant>,
}

const NOTES: &[&str] = &[
    "each variant is the config as given with its overrides only: one reading at a time",
    "a claim's verdict follows report.md's criterion (crates/hgmp-lab/src/report.rs), unchanged",
    "each variant's tables and summaries are in robustness/VARIANT/ (no figures)",
];

/// Plan the five experiments under every variant (or those named in `only`, if not empty; all
/// input errors come out here), run them variant by variant on `jobs` threads (each mission by
/// `exec`), and render the files.
pub fn run(
    options: &Options,
    only: &[String],
    jobs: usize,
    on_progress: &(dyn Fn(Progress) + Sync),
    exec: Exec<'_>,
) -> Result<Files, LabError> {
    let base = plan::load(options.config.as_deref(), &options.overrides)?;
    let varied = varied_keys();
    for o in &options.overrides {
        let key = plan::override_key(o);
        if varied.contains(&key) {
            return Err(LabError::Conflict {
                key: key.to_owned(),
                experiment: NAME.into(),
            });
        }
    }
    let mut variants = variants(&base);
    if let Some(bad) = only
        .iter()
        .find(|n| !variants.iter().any(|v| v.name == **n))
    {
        let known: Vec<&str> = variants.iter().map(|v| v.name.as_str()).collect();
        return Err(LabError::BadOption(format!(
            "--variants: no variant `{bad}` for this config (known: {})",
            known.join(", ")
        )));
    }
    if !only.is_empty() {
        variants.retain(|v| only.contains(&v.name));
    }
    let mut planned = Vec::new();
    for v in &variants {
        let mut o = options.clone();
        o.overrides.extend(v.overrides.iter().cloned());
        let plans: Vec<plan::Plan> = Experiment::ALL
            .iter()
            .map(|&e| plan::plan(e, &o))
            .collect::<Result<_, _>>()?;
        let missions: Vec<runner::Mission> = plans
            .iter()
            .flat_map(|p| p.missions.iter().cloned())
            .collect();
        let distinct = runner::distinct(&missions).1.len();
        planned.push((plans, missions, distinct));
    }
    let total = planned.iter().map(|p| p.2).sum();
    on_progress(Progress { done: 0, total });
    let mut offset = 0;
    let mut outcomes = Vec::new();
    for (plans, missions, distinct) in &planned {
        let at = offset;
        let wrapped = |p: Progress| {
            if p.done > 0 {
                on_progress(Progress {
                    done: at + p.done,
                    total,
                });
            }
        };
        // One variant's reports at a time: a report holds eta_t of every tick.
        let mut reports = runner::run(missions, jobs, &wrapped, exec)?.into_iter();
        let mut mine = Vec::new();
        for p in plans {
            let r: Vec<_> = reports.by_ref().take(p.missions.len()).collect();
            mine.push(output::outcome(p, &r));
        }
        outcomes.push(mine);
        offset += distinct;
    }
    render(&Settings::of(options), options.shard, &variants, &outcomes)
}

/// The files of a run (or shard): every variant's tables and summaries in
/// `robustness/VARIANT/`, `robustness.json`, and for a whole run the matrix as `.md` and `.csv`.
fn render(
    settings: &Settings,
    shard: Option<Shard>,
    variants: &[Variant],
    outcomes: &[Vec<Outcome>],
) -> Result<Files, LabError> {
    let mut files = Files::new();
    let mut stats: Vec<Vec<(Experiment, Statistics)>> = Vec::new();
    for (v, outs) in variants.iter().zip(outcomes) {
        let mut mine = Vec::new();
        for o in outs {
            let (f, s) = output::render_with(o, false)?;
            files.extend(
                f.into_iter()
                    .map(|(n, b)| (format!("{NAME}/{}/{n}", v.name), b)),
            );
            mine.push((o.experiment, s));
        }
        stats.push(mine);
    }
    let rows = shard.is_none().then(|| matrix::rows(variants, &stats));
    let summary = SummaryOut {
        experiment: NAME,
        hgmp_version: env!("CARGO_PKG_VERSION"),
        settings,
        shard,
        variants,
        notes: NOTES,
        claims: rows.as_deref(),
    };
    let mut json = serde_json::to_string_pretty(&summary).expect("a summary always serialises");
    json.push('\n');
    files.push((format!("{NAME}.json"), json.into_bytes()));
    if let Some(rows) = &rows {
        files.push((
            format!("{NAME}.md"),
            matrix::markdown(settings, variants, rows).into_bytes(),
        ));
        files.push((
            format!("{NAME}.csv"),
            matrix::csv(variants, rows).into_bytes(),
        ));
    }
    Ok(files)
}

/// The files of the whole robustness run whose shards' outputs are in `dirs` (`None`: no
/// directory holds a `robustness.json`).
pub fn merge(dirs: &[PathBuf]) -> Result<Option<Files>, LabError> {
    let found: Vec<&PathBuf> = dirs
        .iter()
        .filter(|d| d.join(format!("{NAME}.json")).is_file())
        .collect();
    let Some(first_dir) = found.first() else {
        return Ok(None);
    };
    let mut first: Option<SummaryIn> = None;
    for dir in &found {
        let path = dir.join(format!("{NAME}.json"));
        let s: SummaryIn =
            serde_json::from_str(&output::read(&path)?).map_err(|e| LabError::BadFile {
                path: path.clone(),
                reason: format!("not a robustness summary: {e}"),
            })?;
        if s.experiment != NAME {
            return Err(LabError::BadFile {
                path,
                reason: format!("holds experiment `{}`", s.experiment),
            });
        }
        if s.shard.is_none() {
            return Err(LabError::BadFile {
                path,
                reason: "the output of a whole run, not of a shard".into(),
            });
        }
        if let Some(f) = &first {
            let differs = |what: &str| {
                LabError::Merge(format!(
                    "{NAME}: {what} of {} differs from that of {}",
                    dir.display(),
                    first_dir.display()
                ))
            };
            if s.settings != f.settings {
                return Err(differs("the settings"));
            }
            if s.variants != f.variants {
                return Err(differs("the variants"));
            }
            if s.hgmp_version != f.hgmp_version {
                return Err(differs("the hgmp version"));
            }
        } else {
            first = Some(s);
        }
    }
    let s = first.expect("at least one summary");
    let mut outcomes = Vec::new();
    for v in &s.variants {
        let sub: Vec<PathBuf> = found.iter().map(|d| d.join(NAME).join(&v.name)).collect();
        // Each experiment's shards are checked there: 1..N of one run, each once.
        let outs = output::merge(&sub)?;
        let have: Vec<Experiment> = outs.iter().map(|o| o.experiment).collect();
        if have != Experiment::ALL {
            return Err(LabError::Merge(format!(
                "{NAME}: variant `{}` lacks some of the five experiments' summaries",
                v.name
            )));
        }
        outcomes.push(outs);
    }
    render(&s.settings, None, &s.variants, &outcomes).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_knob_is_varied_once_from_the_config_as_given() {
        let paper = Params::paper();
        let v = variants(&paper);
        let names: Vec<&str> = v.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "as-given",
                "auction.price=first",
                "bargain.order=generous_first",
                "gatherer.ordering=greedy",
                "gatherer.cost_model=cumulative",
                "gatherer.idle=toward_board",
                "hunter.frontier=coordinated",
                "grid.connectivity=8",
                "latency-1",
                "loss-0.1",
                "authors-timing",
                "authors-exploration"
            ]
        );
        // From a config that already reads a knob the other way, the variant goes back.
        let mut p = paper;
        p.gatherer_ordering = PlanOrdering::Greedy;
        let v = variants(&p);
        assert!(v.iter().any(|v| v.name == "gatherer.ordering=optimal"));
        assert!(!v.iter().any(|v| v.name == "gatherer.ordering=greedy"));
    }

    #[test]
    fn the_authors_timing_and_hunters_are_those_of_the_reference_config() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        let reference = hgmp_config::load(&dir.join("reference.toml"), &[]).unwrap();
        let v = variants(&Params::paper());
        let timing = v.iter().find(|v| v.name == "authors-timing").unwrap();
        let ours = hgmp_config::load(&dir.join("paper.toml"), &timing.overrides).unwrap();
        assert_eq!(ours.comms, reference.comms);
        let hunters = v.iter().find(|v| v.name == "authors-exploration").unwrap();
        let ours = hgmp_config::load(&dir.join("paper.toml"), &hunters.overrides).unwrap();
        assert_eq!(
            (
                ours.hunter_frontier_search,
                ours.hunter_frontier_kind,
                ours.hunter_patience_scope,
                ours.board_after_failure
            ),
            (
                reference.hunter_frontier_search,
                reference.hunter_frontier_kind,
                reference.hunter_patience_scope,
                reference.board_after_failure
            )
        );
    }

    #[test]
    fn every_variant_is_valid_config() {
        for v in variants(&Params::paper()) {
            let p = hgmp_config::parse("", std::path::Path::new("."), &v.overrides);
            assert!(p.is_ok(), "{}: {:?}", v.name, p.err());
        }
    }
}
