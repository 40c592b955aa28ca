//! Missions per second of the in-process engine, one thread, release build. Prints medians over
//! several repetitions; run with `cargo bench -p hgmp-engine --bench missions` (add `-- quick`
//! for a short run, and words to run only the cases whose names contain one of them, e.g.
//! `-- quick paper large`).

use hgmp_model::comms::Comms;
use hgmp_model::params::{Allocator, Params, PlanOrdering};
use std::time::{Duration, Instant};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Median over `reps` repetitions of the time of one pass over `seeds`, per mission.
fn per_mission(base: &Params, seeds: u64, reps: usize) -> (Duration, u64) {
    let mut gathered = 0;
    let times = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for s in 0..seeds {
                let mut p = base.clone();
                p.seed = s;
                let r = hgmp_engine::run_inproc(&p).expect("mission runs");
                gathered += r.mission.gathered as u64;
            }
            t.elapsed() / seeds as u32
        })
        .collect();
    (median(times), gathered / reps as u64)
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let words: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "quick" && !a.starts_with('-'))
        .collect();
    let wanted = |name: &str| words.is_empty() || words.iter().any(|w| name.contains(w.as_str()));
    let (seeds, reps) = if quick { (20, 3) } else { (100, 5) };
    println!(
        "hgmp in-process engine, one thread ({} seeds x {} repetitions, median)",
        seeds, reps
    );
    let cases: Vec<(&str, Params)> = {
        let paper = Params::paper();
        let mut q1 = Params::paper();
        q1.gatherer_queue = 1;
        let mut q10 = Params::paper();
        q10.gatherer_queue = 10;
        let mut greedy10 = q10.clone();
        greedy10.gatherer_ordering = PlanOrdering::Greedy;
        let mut single = Params::paper();
        single.scheme = hgmp_model::params::Scheme::SingleType;
        // An imperfect network (SPEC section 12): the comms cases.
        let with = |f: &dyn Fn(&mut Comms)| {
            let mut p = Params::paper();
            f(&mut p.comms);
            p.comms.timeout =
                Comms::default_timeout(p.comms.latency_to_hunter, p.comms.latency_to_gatherer);
            p
        };
        // The paper's mission under each allocator (docs/allocators.md): the baselines' speed
        // goal is at most twice the scheme's time.
        let allocator = |a: Allocator| {
            let mut p = Params::paper();
            p.allocator = a;
            p
        };
        vec![
            ("paper (q_max 4)", paper),
            ("allocator greedy", allocator(Allocator::Greedy)),
            ("allocator ssi", allocator(Allocator::Ssi)),
            ("allocator cbba", allocator(Allocator::Cbba)),
            ("allocator central", allocator(Allocator::Central)),
            ("q_max 1", q1),
            ("q_max 10", q10),
            ("q_max 10 greedy", greedy10),
            ("single-type", single),
            (
                "comms latency 1",
                with(&|c| {
                    c.latency_to_hunter = 1;
                    c.latency_to_gatherer = 1;
                }),
            ),
            (
                "comms latency 8",
                with(&|c| {
                    c.latency_to_hunter = 8;
                    c.latency_to_gatherer = 8;
                }),
            ),
            ("comms loss 0.2", with(&|c| c.loss = 0.2)),
            ("comms range 20", with(&|c| c.range = Some(20.0))),
            ("comms authors", with(&|c| c.latency_to_hunter = 1)),
            (
                "comms all",
                with(&|c| {
                    c.latency_to_hunter = 2;
                    c.latency_to_gatherer = 2;
                    c.loss = 0.2;
                    c.range = Some(30.0);
                }),
            ),
        ]
    };
    println!(
        "{:<18} {:>12} {:>14} {:>10}",
        "case", "ms/mission", "missions/s", "gathered"
    );
    for (name, p) in cases.iter().filter(|(name, _)| wanted(name)) {
        let (d, g) = per_mission(p, seeds, reps);
        println!(
            "{:<18} {:>12.3} {:>14.1} {:>10}",
            name,
            d.as_secs_f64() * 1e3,
            1.0 / d.as_secs_f64(),
            g / seeds
        );
    }
    if wanted("large 1000x1000") {
        large(quick);
    }
    if wanted("swarm 300x300") {
        swarm(quick);
    }
}

fn large(quick: bool) {
    let mut large = Params::paper();
    large.grid_width = 1000;
    large.grid_height = 1000;
    large.hunters = 40;
    large.gatherers = 20;
    large.tasks = 500;
    let (d, g) = per_mission(&large, 1, if quick { 1 } else { 3 });
    println!(
        "{:<18} {:>12.1} {:>14.3} {:>10}",
        "large 1000x1000",
        d.as_secs_f64() * 1e3,
        1.0 / d.as_secs_f64(),
        g
    );
    println!("large: 40 hunters, 20 gatherers, 500 tasks, 1000 ticks");
}

/// `config/swarm.toml`: the paper's mission with 500 agents on a 300x300 grid.
fn swarm(quick: bool) {
    let mut swarm = Params::paper();
    swarm.grid_width = 300;
    swarm.grid_height = 300;
    swarm.hunters = 333;
    swarm.gatherers = 167;
    swarm.tasks = 450;
    let (d, g) = per_mission(&swarm, 1, if quick { 1 } else { 3 });
    println!(
        "{:<18} {:>12.1} {:>14.3} {:>10}",
        "swarm 300x300",
        d.as_secs_f64() * 1e3,
        1.0 / d.as_secs_f64(),
        g
    );
    println!(
        "swarm: 333 hunters, 167 gatherers, 450 tasks, 1000 ticks: {:.2} ms per tick",
        d.as_secs_f64() * 1e3 / swarm.iterations as f64
    );
}
