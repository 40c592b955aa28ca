//! The authors' count (`metrics.authors_count`, SPEC sections 3 and 9): their code's "gathered"
//! is the agreements, so with `agreements` the authors' scores count those; the mission itself
//! is the same, and the report says which count its score is of.

use hgmp_model::params::{AuthorsCount, Params, PlanOrdering};
use hgmp_model::world::World;

fn run(p: &Params) -> (hgmp_model::metrics::Report, Vec<u64>) {
    let mut world = World::new(p).unwrap();
    let mut t = hgmp_engine::inproc::InProc::new(&world);
    let mut digests = Vec::new();
    let r = hgmp_engine::run(&mut world, &mut t, |w| digests.push(w.digest())).unwrap();
    (r, digests)
}

#[test]
fn the_authors_score_counts_agreements_when_asked_and_nothing_else_changes() {
    let mut p = Params::paper();
    p.gatherer_ordering = PlanOrdering::Greedy;
    p.gatherer_queue = 3;
    let mut told_apart = 0;
    for seed in 0..4 {
        p.seed = seed;
        p.authors_count = AuthorsCount::Gathered;
        let (gathered, dg) = run(&p);
        p.authors_count = AuthorsCount::Agreements;
        let (agreements, da) = run(&p);
        assert_eq!(dg, da, "seed {seed}: the same mission");
        let (mg, ma) = (&gathered.mission, &agreements.mission);
        assert_eq!(mg.authors_count, None);
        assert_eq!(ma.authors_count.as_deref(), Some("agreements"));
        // The score is (1 - weighted distance share) times the count.
        let factor = mg.authors_score / mg.gathered as f64;
        let want = factor * ma.agreements as f64;
        assert!((ma.authors_score - want).abs() < 1e-9, "seed {seed}");
        told_apart += u32::from(ma.agreements != mg.gathered);
        // Per agent tau_max / distance * count: hunters count agreements either way; the
        // gatherers' agreements sum to the mission's (no agent was lost).
        let tau = p.iterations as f64;
        let mut agreed = 0.0;
        for (a, b) in gathered.agents.iter().zip(&agreements.agents) {
            assert_eq!(
                (a.role, a.id, a.tasks, a.distance),
                (b.role, b.id, b.tasks, b.distance)
            );
            match a.role {
                hgmp_model::messages::Role::Hunter => assert_eq!(a.authors_score, b.authors_score),
                _ => agreed += b.authors_score * b.distance / tau,
            }
        }
        assert!((agreed - ma.agreements as f64).abs() < 1e-6, "seed {seed}");
        let mut rest = agreements.clone();
        rest.mission.authors_count = None;
        rest.mission.authors_score = mg.authors_score;
        for (r, g) in rest.agents.iter_mut().zip(&gathered.agents) {
            r.authors_score = g.authors_score;
        }
        assert_eq!(
            rest, gathered,
            "seed {seed}: only the authors' scores differ"
        );
    }
    assert!(
        told_apart > 0,
        "agreements and tasks gathered never differed"
    );
}
