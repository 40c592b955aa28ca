//! Round trip of one offer and its reply between two processes, three ways, each in a blocking
//! and in a bounded spin-then-block waiting mode:
//!
//! - `hgmp` (`hgmp.rs`): HGMP's own exchange, run by the agent's own functions. A hunter (this
//!   process) sends a real `RequestWire` offer with `agent::request_over` (what a hunter's
//!   `IpcPeers::request` runs) over the mission's `gatherer/0` request/response service; the
//!   gatherer (a child process) answers with `agent::serve_requests` (what a gatherer agent
//!   runs: check, decode, decide, encode, wake the hunter), the decision being the benchmark's
//!   (accept if its share is at least 0.5). Wake-ups through the mission's bells
//!   (`hgmp_shm::Bells`, a futex word per process), as the runtime does.
//! - `raw` (`raw.rs`): iceoryx2 request/response ping-pong of a `u64`, woken by iceoryx2's
//!   default events (an event service per side, `Listener::timed_wait`: what HGMP used before
//!   the bells); `sem`, the same with iceoryx2's semaphore events (`sem.rs`).
//! - `socket` (`socket.rs`): the same exchange (same message sizes, same checks and conversions) over a Unix
//!   domain stream socket, blocking `read`/`write`; in spin mode the socket is non-blocking and
//!   a read that finds nothing after the spin falls back to a blocking read.
//!
//! Spin mode: both sides poll for up to `SPIN` (20 us), then block. The six cases run
//! interleaved, in rounds, so that they see the same machine load; the figures are
//! microseconds of one round trip as the hunter sees it (send to decoded reply).
//!
//! Run: `cargo bench -p hgmp-ipc --bench roundtrip` (add `-- quick` for 2,000 iterations).
//! On a 2-CPU VM the blocking figures depend on where the scheduler puts the two processes (a
//! wake-up of a halted vCPU costs ~70 us, one on the waker's CPU ~4 us): `-- pin=same` pins
//! both to CPU 0, `-- pin=split` the hunter to CPU 0 and the gatherers to CPU 1 (with
//! `taskset`).
//!
//! `common.rs` holds the modes and the offers, `kids.rs` the child processes.

mod common;
mod hgmp;
mod kids;
mod raw;
mod sem;
mod socket;

use common::{Mode, R, SPIN, err};
use hdrhistogram::Histogram;
use hgmp_shm::{MissionEnv, S, Sizes};
use iceoryx2::prelude::*;
use kids::Pinger;
use std::time::Instant;

/// The hunter's ports of one mode's mission (created before the children start).
pub struct Side {
    pub env: MissionEnv,
    // Declared last: dropped after every port.
    pub services: hgmp_shm::Services,
    _raw: Vec<Box<dyn std::any::Any>>,
    pub node: Node<S>,
    pub sem_node: Node<sem::Sem>,
}

/// Case b's (or d's) services, `KIND/rr`, `KIND/ev/g`, `KIND/ev/h`, on `node`.
fn raw_services<Svc: iceoryx2::service::Service + 'static>(
    env: &MissionEnv,
    node: &Node<Svc>,
    kind: &str,
) -> R<Vec<Box<dyn std::any::Any>>> {
    let svc = |what: &str| env.service(&format!("{kind}/{what}")).map_err(err("name"));
    let rr = node
        .service_builder(&svc("rr")?)
        .request_response::<u64, u64>()
        .create()
        .map_err(err("rr"))?;
    let ev_g = node
        .service_builder(&svc("ev/g")?)
        .event()
        .create()
        .map_err(err("ev/g"))?;
    let ev_h = node
        .service_builder(&svc("ev/h")?)
        .event()
        .create()
        .map_err(err("ev/h"))?;
    Ok(vec![Box::new(rr), Box::new(ev_g), Box::new(ev_h)])
}

fn side(env: MissionEnv) -> R<Side> {
    let node = hgmp_shm::node(&env, "hunter-0").map_err(err("node"))?;
    let sizes = Sizes {
        agents: 2,
        hunters: 1,
        gatherers: 1,
    };
    let svcs = hgmp_shm::create(&node, &env, sizes).map_err(err("services"))?;
    let sem_node = NodeBuilder::new()
        .name(&NodeName::new("hunter-0-sem").map_err(err("node name"))?)
        .config(&env.config)
        .create::<sem::Sem>()
        .map_err(err("sem node"))?;
    let mut raw = raw_services(&env, &node, "raw")?;
    raw.extend(raw_services(&env, &sem_node, "sem")?);
    Ok(Side {
        env,
        services: svcs,
        _raw: raw,
        node,
        sem_node,
    })
}

/// Total and idle jiffies of all CPUs, from /proc/stat.
fn cpu_jiffies() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/stat").ok()?;
    let line = text.lines().next()?;
    let v: Vec<u64> = line
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    let idle = v.get(3)? + v.get(4).copied().unwrap_or(0);
    Some((v.iter().sum(), idle))
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// One case's figures.
struct Stats {
    label: &'static str,
    mode: Mode,
    hist: Histogram<u64>,
}

struct Case {
    stats: Stats,
    pinger: Box<dyn Pinger>,
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1000.0
}

/// Run every case; the children are stopped and every port is dropped before this returns.
fn run(sides: &[Side], iters: u32, warm: u32, rounds: u32) -> R<Vec<Stats>> {
    let mut cases = Vec::new();
    for (side, mode) in sides.iter().zip([Mode::Block, Mode::Spin]) {
        let stats = |label| Stats {
            label,
            mode,
            hist: Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("bounds"),
        };
        cases.push(Case {
            stats: stats("a hgmp"),
            pinger: Box::new(hgmp::pinger(side, mode)?),
        });
        cases.push(Case {
            stats: stats("b raw iceoryx2"),
            pinger: Box::new(raw::pinger(side, &side.node, "raw", mode)?),
        });
        cases.push(Case {
            stats: stats("d raw sem events"),
            pinger: Box::new(raw::pinger(side, &side.sem_node, "sem", mode)?),
        });
        cases.push(Case {
            stats: stats("c unix socket"),
            pinger: Box::new(socket::pinger(side, mode)?),
        });
    }
    let mut i: u32 = 0;
    for c in cases.iter_mut() {
        for _ in 0..warm {
            c.pinger.once(i)?;
            i = i.wrapping_add(1);
        }
    }
    // Cases 0-3 block, 4-7 spin. Each round runs the blocking four, then the spinning four,
    // each four in an order rotated by one every round: which case comes first after a switch
    // of mode changes where the scheduler puts the processes (see the top of this file), so
    // every case gets each position equally often (`rounds` is a multiple of 4).
    for r in 0..rounds {
        // Ctrl-C: iceoryx2's handler keeps the signal; stop here and clean up.
        if sides
            .iter()
            .any(|s| hgmp_shm::termination_requested(&s.node))
        {
            return Err("interrupted".into());
        }
        let n = (iters * (r + 1) / rounds - iters * r / rounds) as usize;
        let order = [0, 1, 2, 3].map(|k| (k + r as usize) % 4);
        for idx in order.iter().copied().chain(order.iter().map(|k| k + 4)) {
            let c = &mut cases[idx];
            // A few unrecorded round trips after switching cases.
            for _ in 0..20 {
                c.pinger.once(i)?;
                i = i.wrapping_add(1);
            }
            for _ in 0..n {
                let t = Instant::now();
                c.pinger.once(i)?;
                let dt = t.elapsed();
                c.stats.hist.saturating_record(dt.as_nanos() as u64);
                i = i.wrapping_add(1);
            }
        }
    }
    Ok(cases
        .into_iter()
        .map(|mut c| {
            c.pinger.stop();
            c.stats
        })
        .collect())
}

fn report(cases: &[Stats]) {
    println!(
        "{:<16} {:<6} {:>8} {:>8} {:>8} {:>9} {:>8}   (us)",
        "case", "mode", "p50", "p99", "p99.9", "max", "n"
    );
    for c in cases {
        let h = &c.hist;
        println!(
            "{:<16} {:<6} {:>8.2} {:>8.2} {:>8.2} {:>9.1} {:>8}",
            c.label,
            c.mode.name(),
            us(h.value_at_quantile(0.5)),
            us(h.value_at_quantile(0.99)),
            us(h.value_at_quantile(0.999)),
            us(h.max()),
            h.len()
        );
    }
    println!();
    for mode in [Mode::Block, Mode::Spin] {
        let q = |label: &str, p: f64| {
            cases
                .iter()
                .find(|c| c.mode == mode && c.label == label)
                .map(|c| c.hist.value_at_quantile(p) as f64)
                .unwrap_or(f64::NAN)
        };
        let ratio = |x: &str, p: f64| q("a hgmp", p) / q(x, p);
        let (ab50, ab99) = (ratio("b raw iceoryx2", 0.5), ratio("b raw iceoryx2", 0.99));
        let (ac50, ac99) = (ratio("c unix socket", 0.5), ratio("c unix socket", 0.99));
        // The targets are on the medians (p50); p99 is shown, not judged.
        let verdict = |ok: bool| if ok { "met" } else { "NOT met" };
        println!(
            "{:<6} a/b p50 {:.2} (target p50 <= 1.5: {}), p99 {:.2}   a/c p50 {:.2} (target p50 < 1: {}), p99 {:.2}",
            mode.name(),
            ab50,
            verdict(ab50 <= 1.5),
            ab99,
            ac50,
            verdict(ac50 < 1.0),
            ac99,
        );
        let dx = |x: &str| q("d raw sem events", 0.5) / q(x, 0.5);
        println!(
            "{:<6} semaphore events: d/b p50 {:.2}, d/c p50 {:.2}",
            mode.name(),
            dx("b raw iceoryx2"),
            dx("c unix socket"),
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(p) = args.iter().position(|a| a == "child") {
        if let Err(e) = kids::child(&args[p + 1..]) {
            eprintln!("roundtrip child: {e}");
            std::process::exit(1);
        }
        return;
    }
    let quick = args.iter().any(|a| a == "quick");
    let pin = args
        .iter()
        .find_map(|a| a.strip_prefix("pin="))
        .unwrap_or("none");
    let (cpu, placement) = match pin {
        "same" => (Some("0"), "hunter and gatherer pinned to CPU 0"),
        "split" => (Some("1"), "hunter pinned to CPU 0, gatherer to CPU 1"),
        _ => (None, "not pinned (the scheduler places both processes)"),
    };
    kids::GATHERER_CPU.set(cpu).expect("set once");
    // Before pinning: afterwards this process sees one CPU.
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    if cpu.is_some()
        && let Err(e) = kids::pin_self()
    {
        eprintln!("roundtrip: {e}");
        std::process::exit(1);
    }
    let (iters, warm, rounds) = if quick {
        (2_000, 200, 12)
    } else {
        (20_000, 1_000, 12)
    };
    let base = hgmp_shm::unique_name();
    let envs: Vec<MissionEnv> = ["blk", "spin"]
        .iter()
        .map(|m| MissionEnv::new(&format!("{base}-{m}")).expect("a mission name"))
        .collect();
    println!(
        "hgmp-ipc round trip, one offer and its reply between two processes: {iters} iterations \
         per case after {warm} warm-up, {rounds} interleaved rounds; spin mode polls {} us then \
         blocks; {placement}",
        SPIN.as_micros()
    );
    let load0 = loadavg();
    let cpu0 = cpu_jiffies();
    let t0 = Instant::now();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> R<Vec<Stats>> {
        let sides = envs
            .iter()
            .map(|e| side(e.clone()))
            .collect::<R<Vec<Side>>>()?;
        run(&sides, iters, warm, rounds)
    }));
    let elapsed = t0.elapsed();
    let cpu1 = cpu_jiffies();
    for e in &envs {
        e.cleanup();
    }
    let left: Vec<_> = envs.iter().flat_map(|e| e.leftovers()).collect();
    match outcome {
        Ok(Ok(cases)) => {
            report(&cases);
            let busy = match (cpu0, cpu1) {
                (Some((t0, i0)), Some((t1, i1))) if t1 > t0 => {
                    format!(
                        "{:.0}%",
                        100.0 * (1.0 - (i1 - i0) as f64 / (t1 - t0) as f64)
                    )
                }
                _ => "?".into(),
            };
            println!(
                "\nmachine: {} CPUs, load average before {load0}, after {}; all CPUs busy {busy} \
                 during the {:.1} s run (this benchmark included)",
                cpus,
                loadavg(),
                elapsed.as_secs_f64()
            );
            if cpu.is_none() {
                println!(
                    "note: not pinned, each pair of processes lands on one CPU (blocking ~4-9 us) or \
                     on two (~50-75 us, a halted vCPU's wake-up) and tends to stay there: compare \
                     blocking figures with `pin=same` / `pin=split`"
                );
            }
            if !left.is_empty() {
                println!("left after cleanup: {left:?}");
            }
        }
        Ok(Err(e)) => {
            eprintln!("roundtrip: {e}");
            std::process::exit(1);
        }
        Err(p) => std::panic::resume_unwind(p),
    }
}
