//! `report.md`: every claim of the paper's section 5 beside what this run measured, and whether
//! the run reproduces it. Each claim has a stated criterion; the verdict is computed from the
//! same statistics as the JSON summaries, never tuned.

use std::fmt::Write as _;

use crate::experiments::{Experiment, Statistics, fairness, margins, queue, single_type};
use crate::plan::RunSettings;

/// Did the run reproduce a claim?
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    Yes,
    No,
    /// The statistic could not be computed (too few missions, zero variance, ...).
    Unknown(String),
}

impl Verdict {
    fn of(ok: bool) -> Verdict {
        if ok { Verdict::Yes } else { Verdict::No }
    }

    fn text(&self) -> String {
        match self {
            Verdict::Yes => "yes".into(),
            Verdict::No => "**no**".into(),
            Verdict::Unknown(why) => format!("unknown ({why})"),
        }
    }
}

/// One claim of the paper with this run's value.
#[derive(Clone, Debug)]
pub struct Claim {
    pub id: &'static str,
    pub claim: &'static str,
    pub paper: &'static str,
    /// How the verdict is decided.
    pub criterion: String,
    pub ours: String,
    pub verdict: Verdict,
}

/// Three significant digits, `inf`/`nan` as such.
fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// A p value: three significant digits, or `< 1e-6`.
fn p(v: f64) -> String {
    if v < 1e-6 { "< 1e-6".into() } else { num(v) }
}

fn fairness_claims(s: &fairness::Stats, out: &mut Vec<Claim>) {
    let (ours, verdict) = match s.hunters_anova.value() {
        Some(a) => (
            format!(
                "F = {}, F crit = {}, p = {}",
                num(a.f),
                num(a.f_crit),
                p(a.p)
            ),
            Verdict::of(!a.reject_h0),
        ),
        None => ("-".into(), unknown(&s.hunters_anova)),
    };
    out.push(Claim {
        id: "E1",
        claim: "hunters are equally effective (Fig. 6a)",
        paper: "one-way ANOVA: F = 0.377, F crit = 2.61, p = 0.77",
        criterion: "ANOVA over the hunters' eta keeps H0 at alpha 0.05".into(),
        ours,
        verdict,
    });
    let (ours, verdict) = match (s.gatherers_t_test.value(), s.gatherers_anova.value()) {
        (Some(t), _) => (
            format!("paired t = {}, dof {}, p = {}", num(t.t), t.dof, p(t.p)),
            Verdict::of(!t.reject_h0),
        ),
        (None, Some(a)) => (
            format!("ANOVA F = {}, p = {}", num(a.f), p(a.p)),
            Verdict::of(!a.reject_h0),
        ),
        (None, None) => ("-".into(), unknown(&s.gatherers_t_test)),
    };
    out.push(Claim {
        id: "E1",
        claim: "gatherers are equally effective (Fig. 6b)",
        paper: "paired t-test, two-sided, D0 = 0: p = 0.315",
        criterion: "the test over the gatherers' eta keeps H0 at alpha 0.05".into(),
        ours,
        verdict,
    });
}

fn unknown<T>(c: &crate::stats::Computed<T>) -> Verdict {
    match c {
        crate::stats::Computed::Unavailable { unavailable } => {
            Verdict::Unknown(unavailable.clone())
        }
        crate::stats::Computed::Value(_) => Verdict::Unknown("not computed".into()),
    }
}

/// Mean of the cells' mean eta_t whose x + y lies in [lo, hi).
fn band_mean(s: &margins::Stats, lo: f64, hi: f64) -> Option<f64> {
    let v: Vec<f64> = s
        .cells
        .iter()
        .filter(|c| {
            let sum = c.x + c.y;
            sum >= lo - 1e-9 && sum < hi - 1e-9 && c.mean_eta_t.is_finite()
        })
        .map(|c| c.mean_eta_t)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Coefficient of variation of the cells' mean eta_t: how much the margins matter.
fn spread(s: &margins::Stats) -> Option<f64> {
    let v: Vec<f64> = s
        .cells
        .iter()
        .map(|c| c.mean_eta_t)
        .filter(|m| m.is_finite())
        .collect();
    if v.len() < 2 {
        return None;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    (mean > 0.0).then(|| var.sqrt() / mean)
}

fn fit_text(s: &margins::Stats) -> String {
    match s.fit.value() {
        Some(f) => format!("; degree-{} fit R^2 = {}", f.degree, num(f.r_squared)),
        None => String::new(),
    }
}

fn gatherer_margin_claims(s: &margins::Stats, out: &mut Vec<Claim>) {
    let (ours, verdict) = match &s.best {
        Some(b) => (
            format!(
                "best cell alpha_g = {}, beta_g = {} (sum {}), mean eta_t {}{}",
                num(b.x),
                num(b.y),
                num(b.x + b.y),
                num(b.mean_eta_t),
                fit_text(s)
            ),
            Verdict::of(b.x + b.y > 0.2 - 1e-9 && b.x + b.y < 0.5 + 1e-9),
        ),
        None => (
            "-".into(),
            Verdict::Unknown("no cell has a finite mean".into()),
        ),
    };
    out.push(Claim {
        id: "E2",
        claim: "eta_t is highest when 0.2 < alpha_g + beta_g < 0.5 (Fig. 7)",
        paper: "the yellow band 0.2 < alpha_g + beta_g < 0.5",
        criterion: "the best cell's alpha_g + beta_g lies in [0.2, 0.5]".into(),
        ours,
        verdict,
    });
    let (below, band) = (band_mean(s, 0.0, 0.2), band_mean(s, 0.2, 0.5 + 2e-9));
    let (ours, verdict) = match (below, band) {
        (Some(lo), Some(mid)) => (
            format!(
                "mean eta_t {} for sums < 0.2 against {} in the band ({}%)",
                num(lo),
                num(mid),
                num(100.0 * lo / mid)
            ),
            Verdict::of(lo < 0.5 * mid),
        ),
        _ => ("-".into(), Verdict::Unknown("no cells in a band".into())),
    };
    out.push(Claim {
        id: "E2",
        claim: "eta_t is vanishingly small when alpha_g + beta_g < 0.2",
        paper: "no agreements are reached",
        criterion: "mean over the cells with sum < 0.2 is below half the band's".into(),
        ours,
        verdict,
    });
    let above = band_mean(s, 0.5 + 2e-9, f64::INFINITY);
    let (ours, verdict) = match (above, band) {
        (Some(hi), Some(mid)) => (
            format!(
                "mean eta_t {} for sums > 0.5 against {} in the band",
                num(hi),
                num(mid)
            ),
            Verdict::of(hi < mid),
        ),
        _ => ("-".into(), Verdict::Unknown("no cells in a band".into())),
    };
    out.push(Claim {
        id: "E2",
        claim: "eta_t falls when alpha_g + beta_g > 0.5",
        paper: "falls gradually",
        criterion: "mean over the cells with sum > 0.5 is below the band's".into(),
        ours,
        verdict,
    });
}

fn hunter_margin_claims(
    hunter: &margins::Stats,
    gatherer: Option<&margins::Stats>,
    out: &mut Vec<Claim>,
) {
    let (lo, hi) = (
        band_mean(hunter, 0.0, 0.4),
        band_mean(hunter, 0.4, f64::INFINITY),
    );
    let (ours, verdict) = match (lo, hi) {
        (Some(lo), Some(hi)) => (
            format!(
                "mean eta_t {} for sums < 0.4 against {} above{}",
                num(lo),
                num(hi),
                fit_text(hunter)
            ),
            Verdict::of(lo < hi),
        ),
        _ => ("-".into(), Verdict::Unknown("no cells in a band".into())),
    };
    out.push(Claim {
        id: "E3",
        claim: "eta_t is low when alpha_h + beta_h < 0.4 (Fig. 8)",
        paper: "only a few agreements below 0.4",
        criterion: "mean over the cells with sum < 0.4 is below the mean over the others".into(),
        ours,
        verdict,
    });
    let (ours, verdict) = match (gatherer.and_then(spread), spread(hunter)) {
        (Some(g), Some(h)) => (
            format!(
                "coefficient of variation of the cell means: gatherers' {}, hunters' {}",
                num(g),
                num(h)
            ),
            Verdict::of(g > h),
        ),
        _ => (
            "-".into(),
            Verdict::Unknown("needs both sweeps with finite means".into()),
        ),
    };
    out.push(Claim {
        id: "E2/E3",
        claim: "the gatherers' margins influence eta_t more than the hunters'",
        paper: "Fig. 7's optimum band is much narrower than Fig. 8's",
        criterion: "the cell means vary more (coefficient of variation) over E2 than E3".into(),
        ours,
        verdict,
    });
}

fn queue_claims(s: &queue::Stats, out: &mut Vec<Claim>) {
    let imp = &s.improvement;
    let (ours, verdict) = match imp.test.value() {
        Some(t) => (
            format!(
                "mean eta_t {} -> {} ({}{}%); t = {}, t crit = {}, p = {}",
                num(t.mean_y),
                num(t.mean_x),
                if t.mean_difference >= 0.0 { "+" } else { "" },
                num(100.0 * t.mean_difference / t.mean_y),
                num(t.t),
                num(t.t_crit),
                p(t.p)
            ),
            Verdict::of(t.reject_h0),
        ),
        None => ("-".into(), unknown(&imp.test)),
    };
    out.push(Claim {
        id: "E4",
        claim: "q_max = 10 raises eta_t by more than 70% over q_max = 1 (Fig. 9)",
        paper: "one-sided paired t, D0 = 0.7 mu_1: t = 3.39, t crit = 1.65, p = 0.0004",
        criterion: format!(
            "the one-sided paired t-test rejects H0: mean(eta_t(10) - eta_t(1)) <= {} mu_1",
            num(imp.d0_fraction)
        ),
        ours,
        verdict,
    });
    let tests: Vec<(u32, Option<bool>)> = s
        .per_queue
        .iter()
        .map(|c| {
            let keep = match (c.gatherers_t_test.value(), c.gatherers_anova.value()) {
                (Some(t), _) => Some(!t.reject_h0),
                (None, Some(a)) => Some(!a.reject_h0),
                (None, None) => None,
            };
            (c.q_max, keep)
        })
        .collect();
    let computed = tests.iter().filter(|t| t.1.is_some()).count();
    let unfair: Vec<String> = tests
        .iter()
        .filter(|t| t.1 == Some(false))
        .map(|t| t.0.to_string())
        .collect();
    let verdict = if computed == 0 {
        Verdict::Unknown("no fairness test could be computed".into())
    } else {
        Verdict::of(unfair.is_empty())
    };
    out.push(Claim {
        id: "E4",
        claim: "gatherers stay equally effective at every q_max (Fig. 10)",
        paper: "no significant difference for any q_max",
        criterion: "the gatherers' test keeps H0 at alpha 0.05 for every q_max".into(),
        ours: if unfair.is_empty() {
            format!("H0 kept for {computed} of {} queue sizes", tests.len())
        } else {
            format!("H0 rejected for q_max {}", unfair.join(", "))
        },
        verdict,
    });
    let sd = |q: u32| {
        s.per_queue
            .iter()
            .find(|c| c.q_max == q)
            .map(|c| c.eta_t.sd)
    };
    let (ours, verdict) = match (sd(1), sd(10)) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() => (
            format!("sd of eta_t {} at q_max 1, {} at q_max 10", num(a), num(b)),
            Verdict::of(b > a),
        ),
        _ => ("-".into(), Verdict::Unknown("q_max 1 or 10 not run".into())),
    };
    out.push(Claim {
        id: "E4",
        claim: "a larger q_max makes eta_t more variable (Fig. 11)",
        paper: "eta_t becomes more variant as q_max grows",
        criterion: "the sd of eta_t at q_max 10 exceeds the sd at q_max 1".into(),
        ours,
        verdict,
    });
}

fn single_type_claims(s: &single_type::Stats, out: &mut Vec<Claim>) {
    let low: Vec<usize> = (0..s.ratios.len())
        .filter(|&i| s.ratios[i] < 0.2 - 1e-9)
        .collect();
    for b in &s.baselines {
        let beats = s
            .curves
            .iter()
            .all(|c| low.iter().all(|&i| c.mean_eta_t[i] > b.mean_eta_t));
        let worst = s
            .curves
            .iter()
            .flat_map(|c| low.iter().map(|&i| c.mean_eta_t[i]))
            .fold(f64::INFINITY, f64::min);
        out.push(Claim {
            id: "E5",
            claim: "HGMP beats the single-type team for rho_h/rho_g < 0.2 at every q_max (Fig. 12)",
            paper: "a distinct advantage below 0.2",
            criterion: format!(
                "every q_max's mean eta_t at ratios < 0.2 exceeds the baseline of {} generalists",
                b.generalists
            ),
            ours: format!(
                "lowest curve value below 0.2: {}; baseline ({} generalists): {}",
                num(worst),
                b.generalists,
                num(b.mean_eta_t)
            ),
            verdict: if low.is_empty() {
                Verdict::Unknown("no ratio below 0.2".into())
            } else {
                Verdict::of(beats)
            },
        });
        let mine: Vec<&single_type::Crossing> = s
            .crossings
            .iter()
            .filter(|c| c.generalists == b.generalists)
            .collect();
        let ours = mine
            .iter()
            .map(|c| match c.ratio {
                Some(r) => format!("q_max {}: {}", c.q_max, num(r)),
                None => format!("q_max {}: {}", c.q_max, c.note),
            })
            .collect::<Vec<_>>()
            .join("; ");
        let near = mine
            .iter()
            .all(|c| c.ratio.is_some_and(|r| (r - 0.6).abs() <= 0.1 + 1e-9));
        out.push(Claim {
            id: "E5",
            claim: "HGMP stays ahead up to rho_h/rho_g = 0.6",
            paper: "the curves meet the baseline near 0.6",
            criterion: format!(
                "every q_max's crossing with the {}-generalist baseline lies in [0.5, 0.7]",
                b.generalists
            ),
            ours,
            verdict: Verdict::of(!mine.is_empty() && near),
        });
    }
}

/// The claims the statistics of `results` test (experiments not present are left out).
pub fn claims(results: &[(Experiment, &Statistics)]) -> Vec<Claim> {
    let mut out = Vec::new();
    let margins_of = |e: Experiment| {
        results.iter().find_map(|(x, s)| match s {
            Statistics::Margins(m) if *x == e => Some(m.as_ref()),
            _ => None,
        })
    };
    for (e, s) in results {
        match (e, s) {
            (_, Statistics::Fairness(f)) => fairness_claims(f, &mut out),
            (Experiment::MarginsGatherer, Statistics::Margins(m)) => {
                gatherer_margin_claims(m, &mut out)
            }
            (_, Statistics::Margins(m)) => {
                hunter_margin_claims(m, margins_of(Experiment::MarginsGatherer), &mut out)
            }
            (_, Statistics::Queue(q)) => queue_claims(q, &mut out),
            (_, Statistics::SingleType(t)) => single_type_claims(t, &mut out),
            // E6 is beyond the paper: it has no claim to test.
            (_, Statistics::Comms(_) | Statistics::Baselines(_)) => {}
        }
    }
    out
}

/// `text` in a markdown table cell.
pub(crate) fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The config a run used, as the reports write it.
pub(crate) fn config_label(config: Option<&str>) -> String {
    config.map_or("the paper's defaults".to_owned(), |c| format!("`{c}`"))
}

/// The overrides a run used, as the reports write them.
pub(crate) fn overrides_label(overrides: &[String]) -> String {
    if overrides.is_empty() {
        return "none".to_owned();
    }
    overrides
        .iter()
        .map(|o| format!("`{}`", cell(o)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `report.md` for `results` (with each experiment's settings and mission count).
pub fn render(results: &[(Experiment, &Statistics, &RunSettings, usize)]) -> String {
    let stats: Vec<(Experiment, &Statistics)> = results.iter().map(|r| (r.0, r.1)).collect();
    let claims = claims(&stats);
    let yes = claims.iter().filter(|c| c.verdict == Verdict::Yes).count();
    let mut md = String::new();
    md.push_str("# HGMP against the paper's section 5\n\n");
    let _ = writeln!(
        md,
        "Written by `hgmp experiment` (hgmp {}) from the statistics in the JSON summaries beside \
         this file. Each claim of Dadvar et al. (2020), section 5, with the paper's number, this \
         run's, the criterion that decides it, and the verdict: {yes} of {} claims reproduced. \
         Nothing was tuned toward the paper; EXPERIMENTS.md discusses why results differ.\n",
        env!("CARGO_PKG_VERSION"),
        claims.len()
    );
    md.push_str("## Runs\n\n| id | experiment | missions | seeds | config | overrides |\n");
    md.push_str("|---|---|---|---|---|---|\n");
    for (e, _, settings, missions) in results {
        let _ = writeln!(
            md,
            "| {} | `{}` | {} | {} | {} | {} |",
            e.id(),
            e.name(),
            missions,
            settings.seeds,
            config_label(settings.config.as_deref()),
            overrides_label(&settings.overrides)
        );
    }
    md.push_str(
        "\n## Claims\n\n| id | claim | paper | HGMP | criterion | reproduced |\n\
         |---|---|---|---|---|---|\n",
    );
    for c in &claims {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            c.id,
            cell(c.claim),
            cell(c.paper),
            cell(&c.ours),
            cell(&c.criterion),
            c.verdict.text()
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::Computed;

    fn sweep(cells: &[(f64, f64, f64)]) -> margins::Stats {
        let cells: Vec<margins::CellMean> = cells
            .iter()
            .map(|&(x, y, m)| margins::CellMean {
                x,
                y,
                missions: 1,
                mean_eta_t: m,
                sd_eta_t: 0.0,
            })
            .collect();
        let best = cells
            .iter()
            .max_by(|a, b| a.mean_eta_t.total_cmp(&b.mean_eta_t))
            .cloned();
        margins::Stats {
            x: "gatherer.alpha",
            y: "gatherer.beta",
            cells,
            best,
            fit: Computed::unavailable("test"),
        }
    }

    #[test]
    fn the_gatherer_band_is_judged_by_its_criteria() {
        // Low below 0.2, best at 0.3, falling above 0.5: all three claims hold.
        let s = sweep(&[(0.0, 0.1, 0.01), (0.1, 0.2, 0.05), (0.3, 0.3, 0.03)]);
        let mut out = Vec::new();
        gatherer_margin_claims(&s, &mut out);
        assert_eq!(out.len(), 3);
        assert!(out.iter().all(|c| c.verdict == Verdict::Yes), "{out:?}");
        // The best cell below the band: the first and second claims fail.
        let s = sweep(&[(0.0, 0.1, 0.09), (0.1, 0.2, 0.05), (0.3, 0.3, 0.03)]);
        let mut out = Vec::new();
        gatherer_margin_claims(&s, &mut out);
        let v: Vec<&Verdict> = out.iter().map(|c| &c.verdict).collect();
        assert_eq!(v, [&Verdict::No, &Verdict::No, &Verdict::Yes]);
    }

    #[test]
    fn influence_compares_the_spread_of_both_sweeps() {
        let g = sweep(&[(0.0, 0.0, 0.01), (0.2, 0.2, 0.05)]);
        let h = sweep(&[(0.0, 0.0, 0.04), (0.5, 0.5, 0.05)]);
        let mut out = Vec::new();
        hunter_margin_claims(&h, Some(&g), &mut out);
        assert_eq!(out[0].verdict, Verdict::Yes, "{:?}", out[0]);
        assert_eq!(out[1].verdict, Verdict::Yes, "{:?}", out[1]);
        let mut out = Vec::new();
        hunter_margin_claims(&g, Some(&h), &mut out);
        assert_eq!(out[1].verdict, Verdict::No);
        let mut out = Vec::new();
        hunter_margin_claims(&h, None, &mut out);
        assert!(matches!(out[1].verdict, Verdict::Unknown(_)));
    }

    #[test]
    fn numbers_keep_three_significant_digits() {
        assert_eq!(num(0.037612), "0.0376");
        assert_eq!(num(2.6158), "2.62");
        assert_eq!(num(-38.4), "-38.4");
        assert_eq!(num(f64::INFINITY), "inf");
        assert_eq!(p(1e-9), "< 1e-6");
    }
}
