//! `hgmp experiment NAME` runs E1-E5 of SPEC section 11 (or `all`), E6 (`comms`, section 12),
//! E7 (`faults`: agents lost), E8 (`baselines`: every allocator against the paper's scheme) or
//! the robustness of the paper's claims in parallel and writes each one's CSV and JSON summary;
//! `hgmp experiment merge DIR...` joins the outputs of `--shard` runs.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use hgmp_lab::{Experiment, LabError, Mission, Options, Progress, SeedRange, Shard};
use hgmp_model::metrics::Report;

use crate::run::TransportKind;

use crate::Failure;

/// Run the experiments of SPEC section 11 (E1-E5), section 12 (E6), E7 (agent loss) or E8 (the
/// allocators) and write their CSV and JSON files, or merge the outputs of shards.
///
/// NAME is fairness (E1), margins-gatherer (E2), margins-hunter (E3), queue (E4),
/// single-type (E5), all (E1-E5), comms (E6: latency, loss and range of the negotiation),
/// baselines (E8: every allocator against the paper's scheme), robustness (the claims of E1-E5
/// under each alternative reading of SPEC.md), faults (E7: agents killed, restarted, a recovery
/// window), or merge (then:
/// hgmp experiment merge DIR... --out DIR).
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// fairness, margins-gatherer, margins-hunter, queue, single-type, all, comms, baselines,
    /// robustness, faults, or merge.
    pub name: String,
    /// merge: the output directories of the shards.
    pub dirs: Vec<PathBuf>,
    /// Mission config (TOML). Without it, the paper's defaults.
    #[arg(long, short)]
    pub config: Option<PathBuf>,
    /// Override a config key for every mission, e.g. `--set mission.iterations=500` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Missions per setup of E1, E4 and E5: seeds 0..N-1 [default: 200].
    #[arg(long, value_name = "N", conflicts_with = "seeds")]
    pub missions: Option<u64>,
    /// Missions per cell of the E2, E3, E6, E7 and E8 sweeps: seeds 0..N-1 [default: 20].
    #[arg(long, value_name = "N", conflicts_with = "seeds")]
    pub cells: Option<u64>,
    /// The seeds of every setup and sweep cell: A..B (A to B-1) or A..=B.
    #[arg(long, value_name = "A..B")]
    pub seeds: Option<String>,
    /// Run shard I of N (I from 1): a contiguous block of the seeds; join with `merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads [default: the number of cores].
    #[arg(long, short, value_name = "J")]
    pub jobs: Option<usize>,
    /// Directory of the output files.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// Degree of the E2/E3 polynomial surface fit [default: 3].
    #[arg(long, value_name = "D")]
    pub degree: Option<u32>,
    /// E4's improvement D0, as a fraction of the mean eta_t at q_max = 1 [default: 0.7].
    #[arg(long, value_name = "X")]
    pub d0: Option<f64>,
    /// E6: the full factorial latency x loss x range (100 cells) instead of latency x loss at
    /// unlimited range plus the ranges at latency 0 and loss 0 (28 cells).
    #[arg(long)]
    pub full_grid: bool,
    /// robustness: run only these variants (comma-separated names, e.g.
    /// `as-given,loss-0.1`) [default: all].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub variants: Vec<String>,
    /// baselines: only these allocators (comma-separated; hunter-gatherer is the reference of
    /// the paired tests) [default: hunter-gatherer,greedy,ssi,cbba,central].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub allocators: Vec<String>,
    /// baselines: only these maps (paper, obstacles) [default: both].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub maps: Vec<String>,
    /// baselines: only these networks (perfect, latency-2, loss-0.2, range-30) [default: all].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub networks: Vec<String>,
    /// baselines: only these fault schedules (none) [default: all].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub faults: Vec<String>,
    /// How each mission runs: `inproc` (this process, fastest) or `ipc` (a world process and one
    /// process per agent, as `hgmp run`; same results, for checking a sample, e.g.
    /// `--transport ipc --missions 5`).
    #[arg(long, value_enum, default_value = "inproc")]
    pub transport: TransportKind,
    /// Print nothing but errors (no progress bar, no list of files).
    #[arg(long, short)]
    pub quiet: bool,
    /// The memory all missions run at once may take (each mission's estimate times --jobs).
    #[command(flatten)]
    pub memory: crate::memory::MemoryArgs,
}

pub(crate) fn failure(e: LabError) -> Failure {
    if e.is_input() {
        Failure::Input(e.to_string())
    } else {
        Failure::Run(anyhow!(e))
    }
}

pub fn experiment(args: ExperimentArgs) -> Result<(), Failure> {
    let results = if args.name == "merge" {
        merge_only(&args)?;
        hgmp_lab::merge(&args.dirs).map_err(failure)?
    } else {
        let robustness = args.name == hgmp_lab::robustness::NAME;
        let faults = args.name == hgmp_lab::faults::NAME;
        let experiments = if robustness || faults {
            Vec::new()
        } else {
            Experiment::select(&args.name).map_err(failure)?
        };
        if args.full_grid && experiments != [Experiment::Comms] && !faults {
            return Err(Failure::Input(
                "--full-grid is for `comms` (E6) only".into(),
            ));
        }
        if !args.variants.is_empty() && !robustness && !faults {
            return Err(Failure::Input("--variants is for `robustness` only".into()));
        }
        let levels = [
            ("--allocators", &args.allocators),
            ("--maps", &args.maps),
            ("--networks", &args.networks),
            ("--faults", &args.faults),
        ];
        if let Some((flag, _)) = levels.iter().find(|l| !l.1.is_empty())
            && experiments != [Experiment::Baselines]
        {
            return Err(Failure::Input(format!("{flag} is for `baselines` only")));
        }
        if !args.dirs.is_empty() {
            return Err(Failure::Input(format!(
                "unexpected argument `{}`: only `merge` takes directories",
                args.dirs[0].display()
            )));
        }
        let mut options = options(&args)?;
        let jobs = match args.jobs {
            Some(0) => return Err(Failure::Input("--jobs 0: at least one thread".into())),
            Some(j) => j,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        options.memory = Some(hgmp_lab::MemoryBudget {
            bytes: args.memory.budget().bytes,
            jobs,
            processes: args.transport == TransportKind::Ipc,
        });
        let bar = progress_bar(args.quiet);
        let on_progress = |p: Progress| {
            if p.done == 0 {
                bar.set_length(p.total as u64);
            } else {
                bar.inc(1);
            }
        };
        let processes;
        let exec: hgmp_lab::runner::Exec<'_> = match args.transport {
            TransportKind::Inproc => &hgmp_lab::runner::inproc,
            TransportKind::Ipc => {
                let exe = std::env::current_exe()
                    .map_err(|e| Failure::Run(anyhow!("finding the hgmp executable: {e}")))?;
                processes = move |m: &Mission| run_processes(&exe, m).map(hgmp_lab::Ran::from);
                &processes
            }
        };
        let results = if faults {
            let o = crate::experiment_faults::options(&args)?;
            hgmp_lab::faults::run(&o, jobs, &on_progress).map(|files| hgmp_lab::Results {
                faults: files,
                ..Default::default()
            })
        } else if robustness {
            hgmp_lab::robustness::run(&options, &args.variants, jobs, &on_progress, exec).map(
                |files| hgmp_lab::Results {
                    robustness: files,
                    ..Default::default()
                },
            )
        } else {
            hgmp_lab::run_with(&experiments, &options, jobs, &on_progress, exec)
        }
        .map_err(failure)?;
        bar.finish_and_clear();
        results
    };
    let paths = hgmp_lab::write(&args.out, &results).map_err(failure)?;
    if !args.quiet {
        for p in paths {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// `merge` takes directories and `--out` only.
fn merge_only(args: &ExperimentArgs) -> Result<(), Failure> {
    let given = [
        ("--config", args.config.is_some()),
        ("--set", !args.overrides.is_empty()),
        ("--missions", args.missions.is_some()),
        ("--cells", args.cells.is_some()),
        ("--seeds", args.seeds.is_some()),
        ("--shard", args.shard.is_some()),
        ("--jobs", args.jobs.is_some()),
        ("--transport", args.transport != TransportKind::Inproc),
        ("--degree", args.degree.is_some()),
        ("--d0", args.d0.is_some()),
        ("--full-grid", args.full_grid),
        ("--variants", !args.variants.is_empty()),
        ("--allocators", !args.allocators.is_empty()),
        ("--maps", !args.maps.is_empty()),
        ("--networks", !args.networks.is_empty()),
        ("--faults", !args.faults.is_empty()),
        ("--max-memory", args.memory.max_memory.is_some()),
    ];
    if let Some((flag, _)) = given.iter().find(|g| g.1) {
        return Err(Failure::Input(format!(
            "merge takes the shards' directories and --out only, not {flag} (the shards' \
             summaries hold their settings)"
        )));
    }
    if args.dirs.is_empty() {
        return Err(Failure::Input(
            "merge needs the shards' output directories: hgmp experiment merge DIR... --out DIR"
                .into(),
        ));
    }
    Ok(())
}

/// One mission as real processes (the world and one per agent), its report read back.
fn run_processes(exe: &std::path::Path, m: &Mission) -> Result<Report, LabError> {
    let what = || {
        format!(
            "multi-process mission of cell {} with seed {}",
            m.cell, m.seed
        )
    };
    let launch = hgmp_ipc::launch::LaunchArgs {
        exe: exe.to_owned(),
        mission: None,
        config: m.source.config.clone(),
        overrides: m.overrides(),
        log_dir: None,
        faults: m.faults.as_ref().map_or(Vec::new(), |f| f.specs.clone()),
        snapshots: Vec::new(),
        world_args: Vec::new(),
        remote: Vec::new(),
        restart: m.faults.as_ref().map(|f| f.policy.clone()),
        timings: Default::default(),
    };
    let launched = hgmp_ipc::launch::launch(&launch, |_| {}).map_err(|e| LabError::Runtime {
        what: what(),
        reason: e.to_string(),
    })?;
    if !launched.leftovers.is_empty() {
        eprintln!(
            "warning: mission {} left {:?}",
            launched.mission, launched.leftovers
        );
    }
    hgmp_engine::output::from_json(&launched.report_json).map_err(|e| LabError::Runtime {
        what: what(),
        reason: format!("reading the world's report: {e}"),
    })
}

fn options(args: &ExperimentArgs) -> Result<Options, Failure> {
    let mut o = Options::new(args.config.clone());
    o.overrides = args.overrides.clone();
    if let Some(text) = &args.seeds {
        let seeds: SeedRange = text.parse().map_err(failure)?;
        o.seeds = seeds;
        o.cell_seeds = seeds;
    }
    if let Some(n) = args.missions {
        o.seeds = SeedRange::first(n).map_err(failure)?;
    }
    if let Some(n) = args.cells {
        o.cell_seeds = SeedRange::first(n).map_err(failure)?;
    }
    if let Some(text) = &args.shard {
        o.shard = Some(text.parse::<Shard>().map_err(failure)?);
    }
    if let Some(d) = args.degree {
        o.degree = d;
    }
    if let Some(d0) = args.d0 {
        o.d0 = d0;
    }
    if args.full_grid {
        o.grid = hgmp_lab::experiments::comms::Grid::Full;
    }
    o.baselines = hgmp_lab::experiments::baselines::Choice::new(
        &args.allocators,
        &args.maps,
        &args.networks,
        &args.faults,
    )
    .map_err(failure)?;
    Ok(o)
}

fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} missions {pos}/{len} [{bar:30}] {percent}% ({elapsed}, ETA {eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}
