//! Same parameters and seed => the same mission, byte for byte; another seed => another mission.

mod support;

use hgmp_engine::inproc::InProc;
use hgmp_engine::output::to_json;
use hgmp_model::params::{Obstacles, Params, PlanOrdering, Scheme};
use hgmp_model::world::World;

fn json(p: &Params) -> String {
    to_json(p, &hgmp_engine::run_inproc(p).unwrap())
}

fn digests(p: &Params) -> Vec<u64> {
    let mut world = World::new(p).unwrap();
    let mut t = InProc::new(&world);
    let mut out = Vec::new();
    hgmp_engine::run(&mut world, &mut t, |w| out.push(w.digest())).unwrap();
    out
}

fn configs() -> Vec<Params> {
    let paper = Params::paper();
    let mut single = Params::paper();
    single.scheme = Scheme::SingleType;
    let mut obstacles = Params::paper();
    obstacles.obstacles = Obstacles::Random { density: 0.2 };
    obstacles.gatherer_queue = 10;
    obstacles.iterations = 300;
    let mut greedy = Params::paper();
    greedy.gatherer_ordering = PlanOrdering::Greedy;
    vec![paper, single, obstacles, greedy]
}

#[test]
fn same_seed_same_bytes() {
    for mut p in configs() {
        p.seed = 11;
        let a = json(&p);
        let b = json(&p);
        assert_eq!(a, b);
        assert_eq!(digests(&p), digests(&p));
    }
}

#[test]
fn different_seeds_different_missions() {
    for p in configs() {
        let runs: Vec<Vec<u64>> = (0..4)
            .map(|s| {
                let mut q = p.clone();
                q.seed = s;
                digests(&q)
            })
            .collect();
        for i in 0..runs.len() {
            for j in (i + 1)..runs.len() {
                assert_ne!(runs[i], runs[j], "seeds {i} and {j} gave the same mission");
            }
        }
    }
}

#[test]
fn report_has_the_documented_fields() {
    let p = Params::paper();
    let v: serde_json::Value = serde_json::from_str(&json(&p)).unwrap();
    let m = &v["mission"];
    for key in ["gamma_t", "cost_total", "eta_t", "gathered", "agreements"] {
        assert!(m[key].is_number(), "mission.{key} missing");
    }
    assert_eq!(
        m["eta_t_per_tick"].as_array().unwrap().len(),
        p.iterations as usize
    );
    let agents = v["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 6);
    for a in agents {
        for key in ["role", "id", "tasks", "cost", "eta"] {
            assert!(!a[key].is_null(), "agents[].{key} missing");
        }
    }
    assert!(m["eta_t"].as_f64().unwrap() > 0.0);
}
