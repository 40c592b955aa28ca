//! The experiments end to end on short missions: the documented JSON fields, shards merged into
//! the bytes of one run, outputs independent of the number of threads, re-weighing of E5.

use std::path::PathBuf;
use std::sync::OnceLock;

use hgmp_lab::experiments::single_type;
use hgmp_lab::table::Table;
use hgmp_lab::{Experiment, Files, LabError, Options, Results, SeedRange, Shard};

/// Small, short missions: a 24x24 grid, 10 tasks, 120 ticks.
fn options(seeds: u64) -> Options {
    let mut o = Options::new(Some(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/paper.toml"
    ))));
    o.overrides = [
        "grid.width=24",
        "grid.height=24",
        "tasks.count=10",
        "mission.iterations=120",
    ]
    .map(String::from)
    .to_vec();
    o.seeds = SeedRange::first(seeds).unwrap();
    o.cell_seeds = SeedRange::first(seeds).unwrap();
    o
}

fn run(exps: &[Experiment], o: &Options, jobs: usize) -> Results {
    hgmp_lab::run(exps, o, jobs, &|_| {}).unwrap()
}

/// The experiments that run one setup per cell: E1, E4 and E5.
const SETUPS: [Experiment; 3] = [
    Experiment::Fairness,
    Experiment::Queue,
    Experiment::SingleType,
];

/// E1, E4 and E5 on seeds 0..4 with 2 threads, run once for the tests that read it.
fn whole() -> &'static Results {
    static WHOLE: OnceLock<Results> = OnceLock::new();
    WHOLE.get_or_init(|| run(&SETUPS, &options(4), 2))
}

fn files(e: Experiment) -> &'static Files {
    whole().files(e).unwrap()
}

fn json(files: &Files, name: &str) -> serde_json::Value {
    let text = &files.iter().find(|f| f.0 == name).unwrap().1;
    serde_json::from_slice(text).unwrap()
}

#[test]
fn fairness_summary_has_the_documented_fields() {
    let files = files(Experiment::Fairness);
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "fairness.csv",
            "fairness.json",
            "fig6-fairness.png",
            "fig6-fairness.svg"
        ]
    );
    let j = json(files, "fairness.json");
    assert_eq!(j["experiment"], "fairness");
    assert_eq!(j["id"], "E1");
    assert_eq!(j["settings"]["seeds"], "0..4");
    assert_eq!(j["missions"], 4);
    assert!(j.get("shard").is_none());
    assert_eq!(j["base_config"]["grid_width"], 24);
    let s = &j["statistics"];
    assert_eq!(s["missions"], 4);
    assert_eq!(s["hunters"].as_array().unwrap().len(), 4);
    assert_eq!(s["hunters"][0]["agent"], "hunter0");
    for f in ["n", "mean", "sd", "min", "q1", "median", "q3", "max"] {
        assert!(s["hunters"][0]["eta"].get(f).is_some(), "{f}");
        assert!(s["eta_t"].get(f).is_some(), "{f}");
    }
    assert_eq!(s["gatherers"].as_array().unwrap().len(), 2);
    let anova = &s["hunters_anova"];
    assert!(anova.get("unavailable").is_none(), "{anova}");
    for f in [
        "groups",
        "n",
        "df_between",
        "df_within",
        "f",
        "f_crit",
        "p",
        "alpha",
        "reject_h0",
    ] {
        assert!(anova.get(f).is_some(), "{f}");
    }
    assert_eq!(anova["df_between"], 3.0);
    assert_eq!(anova["df_within"], 12.0);
    let t = &s["gatherers_t_test"];
    assert!(t.get("unavailable").is_none(), "{t}");
    for f in [
        "n",
        "alternative",
        "mean_difference",
        "d0",
        "t",
        "dof",
        "t_crit",
        "p",
    ] {
        assert!(t.get(f).is_some(), "{f}");
    }
    assert_eq!(t["alternative"], "two_sided");
    assert_eq!(t["dof"], 3.0);
    assert!(s["gatherers_anova"]["unavailable"].is_string());
    // The CSV: a header and one row per mission, with the agents' columns.
    let csv = std::str::from_utf8(&files[0].1).unwrap();
    let t = Table::from_csv("fairness", csv, 2).unwrap();
    assert_eq!(t.rows.len(), 4);
    assert_eq!(&t.header[..3], ["cell", "seed", "scheme"]);
    for c in [
        "eta_t",
        "gamma_t",
        "cost_total",
        "hunter3_eta",
        "gatherer1_cost",
    ] {
        t.column(c).unwrap();
    }
}

/// Run `exps` with `o` as `count` shards (in a shuffled order), write each into its own
/// directory under `root`, and return the directories.
fn shards(exps: &[Experiment], o: &Options, count: u32, root: &std::path::Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    for i in (1..=count).rev() {
        let mut s = o.clone();
        s.shard = Some(Shard { index: i, count });
        let d = root.join(format!("shard{i}"));
        hgmp_lab::write(&d, &run(exps, &s, 1)).unwrap();
        dirs.push(d);
    }
    dirs
}

fn assert_same(whole: &Results, merged: &Results) {
    assert_eq!(whole.report, merged.report);
    assert_eq!(whole.experiments.len(), merged.experiments.len());
    for ((e1, f1), (e2, f2)) in whole.experiments.iter().zip(&merged.experiments) {
        assert_eq!(e1, e2);
        assert_eq!(f1.len(), f2.len());
        for (a, b) in f1.iter().zip(f2) {
            assert_eq!(a.0, b.0);
            assert!(a.1 == b.1, "{} differs after the merge", a.0);
        }
    }
}

#[test]
fn shards_merge_into_the_bytes_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let dirs = shards(&SETUPS, &options(4), 3, dir.path());
    let shard1 = std::fs::read_to_string(dirs[2].join("queue.json")).unwrap();
    assert!(shard1.contains("\"shard\""));
    assert_same(whole(), &hgmp_lab::merge(&dirs).unwrap());
    // A missing or repeated shard is refused.
    let err = hgmp_lab::merge(&dirs[..2]).unwrap_err();
    assert!(matches!(err, LabError::Merge(_)) && err.is_input(), "{err}");
    assert!(err.to_string().contains("shard 1/3 is missing"), "{err}");
    let twice = [dirs[0].clone(), dirs[0].clone(), dirs[1].clone()];
    assert!(hgmp_lab::merge(&twice).is_err());
    // A whole run's output is not a shard.
    let whole_dir = dir.path().join("whole");
    hgmp_lab::write(&whole_dir, whole()).unwrap();
    assert!(hgmp_lab::merge(&[whole_dir]).is_err());
}

/// Missions of 10 ticks on a 12x12 grid: the sweeps' 441 cells stay cheap.
fn tiny(seeds: u64) -> Options {
    let mut o = options(seeds);
    o.overrides = [
        "grid.width=12",
        "grid.height=12",
        "tasks.count=4",
        "mission.iterations=10",
    ]
    .map(String::from)
    .to_vec();
    o
}

#[test]
fn sweeps_merge_into_the_bytes_of_one_run() {
    let exps = [Experiment::MarginsGatherer, Experiment::MarginsHunter];
    let o = tiny(2);
    let whole = run(&exps, &o, 2);
    let dir = tempfile::tempdir().unwrap();
    assert_same(
        &whole,
        &hgmp_lab::merge(&shards(&exps, &o, 2, dir.path())).unwrap(),
    );
    let j = json(&whole.experiments[0].1, "margins-gatherer.json");
    let s = &j["statistics"];
    assert_eq!(
        (s["x"].as_str(), s["y"].as_str()),
        (Some("gatherer.alpha"), Some("gatherer.beta"))
    );
    let cells = s["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 441);
    assert_eq!(
        (cells[1]["x"].as_f64(), cells[1]["y"].as_f64()),
        (Some(0.0), Some(0.025))
    );
    assert_eq!(cells[440]["x"].as_f64(), Some(0.5));
    assert_eq!(cells[0]["missions"], 2);
    assert_eq!(j["settings"]["degree"], 3);
    assert!(s["fit"].get("r_squared").is_some() || s["fit"].get("unavailable").is_some());
    let h = json(&whole.experiments[1].1, "margins-hunter.json");
    assert_eq!(h["statistics"]["cells"][440]["x"].as_f64(), Some(1.0));
}

#[test]
fn outputs_do_not_depend_on_the_number_of_threads() {
    assert!(run(&SETUPS, &options(4), 1) == *whole());
}

#[test]
fn only_all_five_write_a_report() {
    assert!(whole().report.is_none());
    let dir = tempfile::tempdir().unwrap();
    hgmp_lab::write(dir.path(), whole()).unwrap();
    assert!(!dir.path().join("report.md").exists());
}

#[test]
fn single_type_reweighing_reproduces_the_recorded_eta_t() {
    let out = files(Experiment::SingleType);
    let t = Table::from_csv("single-type", std::str::from_utf8(&out[0].1).unwrap(), 2).unwrap();
    let eta = t.column("eta_t").unwrap();
    // paper.toml: rho_h = 0.2, rho_g = 1.
    for r in 0..t.rows.len() {
        let re = single_type::reweighed(&t, r, 0.2, 1.0).unwrap();
        let recorded = t.f64_at(r, eta).unwrap();
        assert!(
            (re - recorded).abs() <= 1e-12 * recorded.abs(),
            "row {r}: {re} vs {recorded}"
        );
    }
    let j = json(out, "single-type.json");
    let s = &j["statistics"];
    assert_eq!(s["ratios"].as_array().unwrap().len(), 11);
    assert_eq!(s["curves"].as_array().unwrap().len(), 3);
    assert_eq!(s["baselines"].as_array().unwrap().len(), 2);
    assert_eq!(s["crossings"].as_array().unwrap().len(), 6);
}

#[test]
fn bad_input_is_refused_before_running() {
    let mut o = options(2);
    o.overrides.push("gatherer.queue=3".into());
    let err = hgmp_lab::run(&[Experiment::Queue], &o, 1, &|_| panic!("ran")).unwrap_err();
    assert!(
        matches!(err, LabError::Conflict { .. }) && err.is_input(),
        "{err}"
    );
    let mut o = options(2);
    o.shard = Some(Shard { index: 1, count: 3 });
    let err = hgmp_lab::run(&[Experiment::Fairness], &o, 1, &|_| panic!("ran")).unwrap_err();
    assert!(matches!(err, LabError::BadShard { .. }), "{err}");
    let mut o = options(2);
    o.overrides.push("grid.width=-3".into());
    let err = hgmp_lab::run(&[Experiment::Fairness], &o, 1, &|_| panic!("ran")).unwrap_err();
    assert!(
        matches!(err, LabError::Config(_)) && err.is_input(),
        "{err}"
    );
    assert!(matches!(
        Experiment::select("fairnes"),
        Err(LabError::UnknownExperiment { .. })
    ));
}

#[test]
fn queue_summary_has_the_documented_fields() {
    let files = files(Experiment::Queue);
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        &names[..3],
        ["queue.csv", "queue-convergence.csv", "queue.json"]
    );
    assert_eq!(names.len(), 9, "{names:?}");
    let j = json(files, "queue.json");
    assert_eq!(j["settings"]["d0"], 0.7);
    let s = &j["statistics"];
    let per = s["per_queue"].as_array().unwrap();
    assert_eq!(per.len(), 10);
    assert_eq!(
        (per[0]["q_max"].as_u64(), per[9]["q_max"].as_u64()),
        (Some(1), Some(10))
    );
    assert_eq!(per[0]["eta_t"]["n"], 4);
    assert!(per[0].get("gatherers_t_test").is_some());
    let imp = &s["improvement"];
    assert_eq!(
        (imp["q_low"].as_u64(), imp["q_high"].as_u64()),
        (Some(1), Some(10))
    );
    let mu = imp["mu_low"].as_f64().unwrap();
    assert_eq!(mu, per[0]["eta_t"]["mean"].as_f64().unwrap());
    if imp["test"].get("unavailable").is_none() {
        assert_eq!(imp["test"]["alternative"], "greater");
        assert!((imp["test"]["d0"].as_f64().unwrap() - 0.7 * mu).abs() < 1e-15);
    }
    let curves = s["convergence"].as_array().unwrap();
    let qs: Vec<u64> = curves
        .iter()
        .map(|c| c["q_max"].as_u64().unwrap())
        .collect();
    assert_eq!(qs, [1, 4, 10]);
    let ticks: Vec<u64> = curves[0]["ticks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap())
        .collect();
    assert_eq!(ticks, (1..=12).map(|i| i * 10).collect::<Vec<_>>());
    assert_eq!(curves[0]["mean_eta_t"].as_array().unwrap().len(), 12);
}

/// `--max-memory`: each cell's mission, times the missions run at once, must fit the budget;
/// checked before any world is built, and an input error.
#[test]
fn missions_beyond_the_memory_budget_are_refused_when_planned() {
    let mut o = options(4);
    let each = hgmp_config::parse("", std::path::Path::new("."), &o.overrides)
        .unwrap()
        .memory_estimate()
        .in_process();
    o.memory = Some(hgmp_lab::MemoryBudget {
        bytes: 3 * each,
        jobs: 3,
        processes: false,
    });
    hgmp_lab::plan::plan(Experiment::Fairness, &o).expect("three at once fit");
    o.memory = Some(hgmp_lab::MemoryBudget {
        bytes: 3 * each,
        jobs: 4,
        processes: false,
    });
    let e = hgmp_lab::plan::plan(Experiment::Fairness, &o).unwrap_err();
    assert!(matches!(e, LabError::Memory { at_once: 4, .. }), "{e:?}");
    assert!(e.is_input());
    let text = e.to_string();
    assert!(text.contains("for the 4 run at once (--jobs)"), "{text}");
    assert!(
        text.contains("raise the budget with --max-memory"),
        "{text}"
    );
}
