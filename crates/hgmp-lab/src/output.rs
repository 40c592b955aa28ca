//! The files of an experiment: `NAME.csv` (one row per mission, and `queue-convergence.csv` for
//! E4) and `NAME.json` (settings, statistics, the base config). A merge of shards rebuilds the
//! tables of the whole run and renders them the same way, so it gives the same bytes as one run.

use std::fs;
use std::path::{Path, PathBuf};

use hgmp_model::metrics::Report;
use serde::{Deserialize, Serialize};

use crate::error::LabError;
use crate::experiments::{Context, Experiment, Statistics};
use crate::plan::{Plan, RunSettings, ShardInfo};
use crate::runner::Ran;
use crate::table::{self, MissionRow, Table};

/// What the notes of every summary say.
pub const NOTES: &[&str] = &[
    "eta of an agent with no accomplishment and zero cost is 0, not NaN (SPEC section 9); \
     an infinite eta (tasks at zero cost) is `inf` in the CSV and null here",
    "means, box-plot numbers and tests are over finite values only; `non_finite` fields count \
     the values (or pairs) left out",
    "a statistic that cannot be computed is {\"unavailable\": reason}",
    "quantiles (q1, median, q3) are statrs's, R type 8 (median-unbiased)",
];

/// The results of an experiment (or of one shard of it) before they are rendered.
#[derive(Debug)]
pub struct Outcome {
    pub experiment: Experiment,
    pub settings: RunSettings,
    pub shard: Option<ShardInfo>,
    /// The config with the user's overrides (JSON of `Params`).
    pub base_config: serde_json::Value,
    /// In `Experiment::tables()` order.
    pub tables: Vec<Table>,
}

/// The outcome of `plan` from `reports`, which are in the order of `plan.missions`.
pub fn outcome(plan: &Plan, reports: &[Ran]) -> Outcome {
    let rows: Vec<MissionRow<'_>> = plan
        .missions
        .iter()
        .zip(reports)
        .map(|(m, ran)| MissionRow {
            cell: m.cell,
            settings: &plan.cells[m.cell].settings,
            faults: &plan.cells[m.cell].faults,
            restart: plan.cells[m.cell].restart.as_deref(),
            seed: m.seed,
            report: &ran.report,
            gathers: ran.gathers.as_ref(),
        })
        .collect();
    let watched = plan.experiment.watches();
    let mut tables = vec![table::mission_table(plan.experiment.name(), &rows, watched)];
    let refs: Vec<(usize, u64, &Report)> =
        rows.iter().map(|r| (r.cell, r.seed, r.report)).collect();
    tables.extend(plan.experiment.extra_tables(&plan.cells, &refs));
    Outcome {
        experiment: plan.experiment,
        settings: plan.settings.clone(),
        shard: plan.shard,
        base_config: serde_json::to_value(&plan.base).expect("parameters always serialise"),
        tables,
    }
}

/// An experiment's summary JSON (`NAME.json`): the fields every experiment's summary has, with
/// its own statistics (E7's are its own type).
#[derive(Serialize)]
pub(crate) struct SummaryOut<'a, S: Serialize> {
    pub experiment: &'static str,
    pub id: &'static str,
    pub hgmp_version: &'static str,
    pub settings: &'a RunSettings,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardInfo>,
    pub missions: usize,
    pub files: Vec<String>,
    pub notes: &'static [&'static str],
    pub statistics: &'a S,
    pub base_config: &'a serde_json::Value,
}

#[derive(Deserialize)]
struct SummaryIn {
    experiment: String,
    hgmp_version: String,
    settings: RunSettings,
    shard: Option<ShardInfo>,
    base_config: serde_json::Value,
}

/// An experiment's files: (file name, bytes).
pub type Files = Vec<(String, Vec<u8>)>;

/// The files of `outcome`: its tables as CSV, its JSON summary, then (for a whole run, not a
/// shard) its figures as PNG and SVG; with the statistics they were drawn from.
pub fn render(outcome: &Outcome) -> Result<(Files, Statistics), LabError> {
    render_with(outcome, outcome.shard.is_none())
}

/// As [`render`], drawing the figures only if `figures` (and never for a shard).
pub fn render_with(outcome: &Outcome, figures: bool) -> Result<(Files, Statistics), LabError> {
    let ctx = Context {
        degree: outcome.settings.degree.unwrap_or(3),
        d0: outcome.settings.d0.unwrap_or(0.7),
        base: &outcome.base_config,
        baselines: outcome.settings.baselines.as_ref(),
    };
    let statistics = outcome.experiment.summarize(&outcome.tables, &ctx)?;
    let mut files: Files = outcome
        .tables
        .iter()
        .map(|t| (format!("{}.csv", t.name), t.to_csv().into_bytes()))
        .collect();
    let mut figures = match outcome.shard {
        None if figures => crate::figures::draw(outcome.experiment, &outcome.tables, &statistics)?,
        _ => Vec::new(),
    };
    if let (None, Statistics::Baselines(s)) = (outcome.shard, &statistics) {
        let seeds = outcome.settings.seeds.to_string();
        let md = crate::experiments::baselines::markdown(s, &seeds);
        figures.insert(0, ("baselines.md".to_owned(), md.into_bytes()));
    }
    let summary = SummaryOut {
        experiment: outcome.experiment.name(),
        id: outcome.experiment.id(),
        hgmp_version: env!("CARGO_PKG_VERSION"),
        settings: &outcome.settings,
        shard: outcome.shard,
        missions: outcome.tables[0].rows.len(),
        files: files.iter().chain(&figures).map(|f| f.0.clone()).collect(),
        notes: NOTES,
        statistics: &statistics,
        base_config: &outcome.base_config,
    };
    let mut json = serde_json::to_string_pretty(&summary).expect("a summary always serialises");
    json.push('\n');
    files.push((
        format!("{}.json", outcome.experiment.name()),
        json.into_bytes(),
    ));
    files.extend(figures);
    Ok((files, statistics))
}

/// Write `files` into `dir` (created if needed, as are the folders of names like `a/b.csv`);
/// the paths written.
pub fn write(dir: &Path, files: &Files) -> Result<Vec<PathBuf>, LabError> {
    let mut out = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        let folder = path.parent().unwrap_or(dir);
        fs::create_dir_all(folder).map_err(|source| LabError::Write {
            path: folder.to_owned(),
            source,
        })?;
        fs::write(&path, text).map_err(|source| LabError::Write {
            path: path.clone(),
            source,
        })?;
        out.push(path);
    }
    Ok(out)
}

pub(crate) fn read(path: &Path) -> Result<String, LabError> {
    hgmp_config::files::read_text(path, hgmp_config::files::RESULTS).map_err(|source| {
        LabError::Read {
            path: path.to_owned(),
            source,
        }
    })
}

/// The outcomes of the whole runs whose shards' outputs are in `dirs`: for each experiment
/// with a `NAME.json` in some of them, those must be shards 1..N of one run, each once. None
/// (an empty list) when no directory holds an experiment's summary.
pub fn merge(dirs: &[PathBuf]) -> Result<Vec<Outcome>, LabError> {
    for d in dirs {
        if !d.is_dir() {
            return Err(LabError::Merge(format!(
                "{} is not a directory",
                d.display()
            )));
        }
    }
    let mut outcomes = Vec::new();
    for experiment in Experiment::EVERY {
        let json = format!("{}.json", experiment.name());
        let found: Vec<&PathBuf> = dirs.iter().filter(|d| d.join(&json).is_file()).collect();
        if !found.is_empty() {
            outcomes.push(merge_one(experiment, &found)?);
        }
    }
    Ok(outcomes)
}

fn merge_one(experiment: Experiment, dirs: &[&PathBuf]) -> Result<Outcome, LabError> {
    let mut shards = read_shards(experiment.name(), dirs)?;
    let mut tables = Vec::new();
    for (name, keys) in experiment.tables() {
        tables.push(join_tables(&name, keys, &shards)?);
    }
    let s = shards.swap_remove(0);
    Ok(Outcome {
        experiment,
        settings: s.settings,
        shard: None,
        base_config: s.base_config,
        tables,
    })
}

/// What a shard's summary `NAME.json` says of the run it is part of.
pub(crate) struct ShardSummary {
    pub dir: PathBuf,
    pub shard: ShardInfo,
    pub settings: RunSettings,
    pub base_config: serde_json::Value,
}

/// The summaries `NAME.json` in `dirs`, in shard order, checked to be shards 1..N of one run
/// (the same settings, config and version; each once, with its slice of the seeds).
pub(crate) fn read_shards(name: &str, dirs: &[&PathBuf]) -> Result<Vec<ShardSummary>, LabError> {
    let mut shards: Vec<(ShardSummary, String)> = Vec::new();
    for dir in dirs {
        let path = dir.join(format!("{name}.json"));
        let s: SummaryIn = serde_json::from_str(&read(&path)?).map_err(|e| LabError::BadFile {
            path: path.clone(),
            reason: format!("not an experiment summary: {e}"),
        })?;
        let bad = |reason: String| LabError::BadFile {
            path: path.clone(),
            reason,
        };
        if s.experiment != name {
            return Err(bad(format!("holds experiment `{}`", s.experiment)));
        }
        let Some(shard) = s.shard else {
            return Err(bad("the output of a whole run, not of a shard".into()));
        };
        let summary = ShardSummary {
            dir: dir.to_path_buf(),
            shard,
            settings: s.settings,
            base_config: s.base_config,
        };
        shards.push((summary, s.hgmp_version));
    }
    shards.sort_by_key(|s| s.0.shard.index);
    let (first, version) = &shards[0];
    let count = first.shard.count;
    for (s, v) in &shards {
        let differs = |what: &str| {
            LabError::Merge(format!(
                "{name}: {what} of {} differs from that of {}",
                s.dir.display(),
                first.dir.display()
            ))
        };
        if s.settings != first.settings {
            return Err(differs("the settings"));
        }
        if s.base_config != first.base_config {
            return Err(differs("the config"));
        }
        if v != version {
            return Err(differs("the hgmp version"));
        }
        if s.shard.count != count {
            return Err(differs("the shard count"));
        }
        let expected = s.settings.seeds.shard(crate::seeds::Shard {
            index: s.shard.index,
            count,
        });
        if expected.ok() != Some(s.shard.seeds) {
            return Err(LabError::Merge(format!(
                "{name}: shard {}/{count} of {} says it ran seeds {}, not its slice of {}",
                s.shard.index,
                s.dir.display(),
                s.shard.seeds,
                s.settings.seeds
            )));
        }
    }
    for i in 1..=count {
        let n = shards.iter().filter(|s| s.0.shard.index == i).count();
        if n != 1 {
            let what = if n == 0 {
                "is missing"
            } else {
                "is given more than once"
            };
            return Err(LabError::Merge(format!("{name}: shard {i}/{count} {what}")));
        }
    }
    Ok(shards.into_iter().map(|s| s.0).collect())
}

/// The table `NAME.csv` of every shard (with `keys` key columns), joined and sorted.
pub(crate) fn join_tables(
    name: &str,
    keys: usize,
    shards: &[ShardSummary],
) -> Result<Table, LabError> {
    let mut merged: Option<Table> = None;
    for s in shards {
        let path = s.dir.join(format!("{name}.csv"));
        let t = Table::from_csv(name, &read(&path)?, keys).map_err(|reason| LabError::BadFile {
            path: path.clone(),
            reason,
        })?;
        match &mut merged {
            None => merged = Some(t),
            Some(m) if m.header == t.header => m.rows.extend(t.rows),
            Some(_) => {
                return Err(LabError::BadFile {
                    path,
                    reason: format!(
                        "its columns differ from those of the first shard's {name}.csv"
                    ),
                });
            }
        }
    }
    let mut t = merged.expect("at least one shard");
    t.sort()?;
    Ok(t)
}
