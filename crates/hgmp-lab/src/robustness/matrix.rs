//! The robustness matrix: each claim of `report.md` (rows) under each variant (columns),
//! reproduced or not with this run's value, as JSON rows, Markdown and CSV. The verdicts are
//! `report::claims`'s, computed from each variant's statistics exactly as for `report.md`.

use std::fmt::Write as _;

use serde::Serialize;

use super::{Settings, Variant};
use crate::experiments::{Experiment, Statistics};
use crate::report::{self, Claim, Verdict, cell};
use crate::table::Table;

/// One claim under one variant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Entry {
    pub variant: String,
    /// `yes`, `no`, `unknown` (the statistic could not be computed) or `-` (not evaluated).
    pub reproduced: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// This variant's value, as report.md writes it.
    pub value: String,
}

/// One claim under every variant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    pub id: &'static str,
    pub claim: &'static str,
    pub paper: &'static str,
    pub criterion: String,
    /// Variants under which it is reproduced, of those where it could be decided.
    pub holds_under: usize,
    pub decided: usize,
    /// `holds under every reading`, `fails under every reading` or `depends on the reading`.
    pub robustness: &'static str,
    pub results: Vec<Entry>,
}

fn entry(variant: &str, verdict: Option<(&Verdict, &str)>) -> Entry {
    let (reproduced, reason, value) = match verdict {
        Some((Verdict::Yes, v)) => ("yes", None, v),
        Some((Verdict::No, v)) => ("no", None, v),
        Some((Verdict::Unknown(why), v)) => ("unknown", Some(why.clone()), v),
        None => ("-", None, "not evaluated"),
    };
    Entry {
        variant: variant.to_owned(),
        reproduced,
        reason,
        value: value.to_owned(),
    }
}

/// The rows, in report.md's order of claims (those of the first variant first); a claim is
/// the same across variants when its id, text and criterion are.
pub fn rows(variants: &[Variant], stats: &[Vec<(Experiment, Statistics)>]) -> Vec<Row> {
    let claims: Vec<Vec<Claim>> = stats
        .iter()
        .map(|s| {
            let refs: Vec<(Experiment, &Statistics)> = s.iter().map(|(e, s)| (*e, s)).collect();
            report::claims(&refs)
        })
        .collect();
    rows_of(variants, &claims)
}

/// The rows from each variant's claims.
fn rows_of(variants: &[Variant], claims: &[Vec<Claim>]) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::new();
    for (i, (v, cs)) in variants.iter().zip(claims).enumerate() {
        for c in cs {
            let at = rows
                .iter()
                .position(|r| r.id == c.id && r.claim == c.claim && r.criterion == c.criterion);
            let row = match at {
                Some(k) => &mut rows[k],
                None => {
                    rows.push(Row {
                        id: c.id,
                        claim: c.claim,
                        paper: c.paper,
                        criterion: c.criterion.clone(),
                        holds_under: 0,
                        decided: 0,
                        robustness: "",
                        results: variants.iter().map(|v| entry(&v.name, None)).collect(),
                    });
                    rows.last_mut().expect("just pushed")
                }
            };
            row.results[i] = entry(&v.name, Some((&c.verdict, &c.ours)));
        }
    }
    for r in &mut rows {
        r.holds_under = r.results.iter().filter(|e| e.reproduced == "yes").count();
        r.decided = r
            .results
            .iter()
            .filter(|e| e.reproduced == "yes" || e.reproduced == "no")
            .count();
        r.robustness = if r.decided == 0 {
            "undecided"
        } else if r.holds_under == r.decided {
            "holds under every reading"
        } else if r.holds_under == 0 {
            "fails under every reading"
        } else {
            "depends on the reading"
        };
    }
    rows
}

fn short(e: &Entry) -> &'static str {
    match e.reproduced {
        "yes" => "yes",
        "no" => "**no**",
        "unknown" => "?",
        _ => "-",
    }
}

/// `robustness.md`.
pub fn markdown(settings: &Settings, variants: &[Variant], rows: &[Row]) -> String {
    let mut md = String::from("# Robustness of the paper's claims to the SPEC's readings\n\n");
    let robust = rows
        .iter()
        .filter(|r| r.robustness == "holds under every reading")
        .count();
    let depends = rows
        .iter()
        .filter(|r| r.robustness == "depends on the reading")
        .count();
    let _ = writeln!(
        md,
        "Written by `hgmp experiment robustness` (hgmp {}). Each claim of `report.md` under \
         each variant: the config as given with one reading of SPEC.md changed (a knob set to \
         another of its values, or an imperfect network of SPEC section 12). Of {} claims, {robust} \
         hold under every reading, {depends} depend on the reading and the others fail under \
         every one. The criteria are report.md's.\n",
        env!("CARGO_PKG_VERSION"),
        rows.len()
    );
    let _ = writeln!(
        md,
        "Config: {}; overrides: {}; seeds {} per setup of E1, E4 and E5, {} per E2/E3 cell.\n",
        report::config_label(settings.config.as_deref()),
        report::overrides_label(&settings.overrides),
        settings.seeds,
        settings.cell_seeds
    );
    md.push_str("## Variants\n\n| # | variant | reading | overrides |\n|---|---|---|---|\n");
    for (i, v) in variants.iter().enumerate() {
        let o: Vec<String> = v.overrides.iter().map(|o| format!("`{o}`")).collect();
        let _ = writeln!(
            md,
            "| V{i} | `{}` | {} | {} |",
            v.name,
            cell(&v.reading),
            if o.is_empty() {
                "none".into()
            } else {
                o.join(" ")
            }
        );
    }
    md.push_str("\n## Matrix\n\nyes: reproduced; **no**: not; ?: could not be computed.\n\n");
    md.push_str("| id | claim |");
    for i in 0..variants.len() {
        let _ = write!(md, " V{i} |");
    }
    md.push_str(" holds under |\n|---|---|");
    md.push_str(&"---|".repeat(variants.len() + 1));
    md.push('\n');
    for r in rows {
        // A claim tested against two baselines (E5) is told apart by its criterion.
        let twice = rows
            .iter()
            .filter(|o| o.id == r.id && o.claim == r.claim)
            .count()
            > 1;
        let claim = if twice {
            format!("{} ({})", r.claim, r.criterion)
        } else {
            r.claim.to_owned()
        };
        let _ = write!(md, "| {} | {} |", r.id, cell(&claim));
        for e in &r.results {
            let _ = write!(md, " {} |", short(e));
        }
        let _ = writeln!(
            md,
            " {} of {}: {} |",
            r.holds_under, r.decided, r.robustness
        );
    }
    md.push_str("\n## Values\n\n| id | claim | variant | reproduced | value |\n");
    md.push_str("|---|---|---|---|---|\n");
    for r in rows {
        for e in &r.results {
            let _ = writeln!(
                md,
                "| {} | {} | `{}` | {} | {} |",
                r.id,
                cell(r.claim),
                e.variant,
                short(e),
                cell(&e.value)
            );
        }
    }
    md
}

/// `robustness.csv`: one row per claim and variant.
pub fn csv(variants: &[Variant], rows: &[Row]) -> String {
    let header = [
        "id",
        "claim",
        "criterion",
        "variant",
        "overrides",
        "reproduced",
        "value",
    ];
    let mut body = Vec::new();
    for r in rows {
        for (e, v) in r.results.iter().zip(variants) {
            body.push(vec![
                r.id.to_owned(),
                r.claim.to_owned(),
                r.criterion.clone(),
                e.variant.clone(),
                v.overrides.join(" "),
                e.reproduced.to_owned(),
                e.value.clone(),
            ]);
        }
    }
    Table {
        name: "robustness".into(),
        header: header.map(String::from).to_vec(),
        rows: body,
        keys: 0,
    }
    .to_csv()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variant(name: &str) -> Variant {
        Variant {
            name: name.into(),
            reading: format!("reading {name}"),
            overrides: vec![format!("{name}=1")],
        }
    }

    fn claim(id: &'static str, criterion: &str, verdict: Verdict, ours: &str) -> Claim {
        Claim {
            id,
            claim: "a claim | with a bar",
            paper: "p",
            criterion: criterion.into(),
            ours: ours.into(),
            verdict,
        }
    }

    fn settings() -> Settings {
        Settings {
            config: None,
            overrides: Vec::new(),
            seeds: crate::seeds::SeedRange { start: 0, end: 4 },
            cell_seeds: crate::seeds::SeedRange { start: 0, end: 2 },
            degree: 3,
            d0: 0.7,
        }
    }

    #[test]
    fn the_matrix_matches_claims_across_variants() {
        let vs = [variant("a"), variant("b"), variant("c")];
        let claims = vec![
            vec![
                claim("E1", "k1", Verdict::Yes, "1.0"),
                claim("E1", "k2", Verdict::No, "2.0"),
            ],
            // Another order, and a claim the first variant does not have.
            vec![
                claim("E1", "k2", Verdict::Yes, "2.5"),
                claim("E1", "k1", Verdict::Yes, "1.5"),
                claim("E9", "k3", Verdict::No, "3"),
            ],
            vec![
                claim("E1", "k1", Verdict::Unknown("too few".into()), "-"),
                claim("E1", "k2", Verdict::No, "2.9"),
            ],
        ];
        let rows = rows_of(&vs, &claims);
        assert_eq!(rows.len(), 3);
        let md = markdown(&settings(), &vs, &rows);
        assert!(
            md.contains("| E1 | a claim \\| with a bar (k1) | yes | yes | ? |"),
            "a claim tested twice shows its criterion: {md}"
        );
        let verdicts = |r: &Row| r.results.iter().map(|e| e.reproduced).collect::<Vec<_>>();
        assert_eq!(verdicts(&rows[0]), ["yes", "yes", "unknown"]);
        assert_eq!(rows[0].robustness, "holds under every reading");
        assert_eq!((rows[0].holds_under, rows[0].decided), (2, 2));
        assert_eq!(rows[0].results[2].reason.as_deref(), Some("too few"));
        assert_eq!(verdicts(&rows[1]), ["no", "yes", "no"]);
        assert_eq!(rows[1].robustness, "depends on the reading");
        assert_eq!(rows[1].results[1].value, "2.5");
        assert_eq!(verdicts(&rows[2]), ["-", "no", "-"]);
        assert_eq!(rows[2].robustness, "fails under every reading");

        let md = markdown(&settings(), &vs, &rows);
        assert!(md.contains("| E1 | a claim \\| with a bar (k2) | **no** | yes | **no** | 1 of 3: depends on the reading |"), "{md}");
        assert!(md.contains("| V2 | `c` | reading c | `c=1` |"), "{md}");
        let csv = csv(&vs, &rows);
        let t = Table::from_csv("robustness", &csv, 0).unwrap();
        assert_eq!(t.rows.len(), 9);
        assert_eq!(t.rows[4][3..], ["b", "b=1", "yes", "2.5"].map(String::from));
    }
}
