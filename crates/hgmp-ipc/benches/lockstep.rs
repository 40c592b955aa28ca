//! The floor of a lockstep tick: a world and N agent processes that do nothing but what the
//! runtime's messaging does in a tick, with no model at all. Each tick has two phases (the
//! fewest a mission can have: phase 1 and the fused phases 2-3, `docs/architecture.md`); in
//! each the world publishes a real `Phase` sample on the mission's `phase` service and rings
//! everyone's door (`hgmp_shm::Bells`, one `FUTEX_WAKE`), every agent wakes, reads it, in the second
//! phase writes over its working set (`touch` KB, one store a cache line: a hunter's known map on the
//! swarm's 300 x 300 grid is 352 KB), publishes a `ToWorld` reply on `up` and rings the world;
//! the world's barrier takes N replies. `up` is the mission's (`shards`: a service per 32 slots,
//! `hgmp_shm::UpSub`), or one service for everyone (`one`, as before the shards), or one per
//! agent (`slots`, of which the barrier reads those still due). What a mission costs beyond this is the model's work
//! and the messages' contents.
//!
//! Run: `cargo bench -p hgmp-ipc --bench lockstep` (`-- agents=6,96,500 ticks=200 touch=0,352
//! runs=3 up=shards,one,slots`). Prints ticks per second (median of the runs), the CPU of the whole machine per
//! tick and per agent and tick, and the context switches per tick.

use hgmp_proto::Header;
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::world_to_agent::Phase;
use hgmp_shm::MissionEnv;
use hgmp_shm::Sizes;
use hgmp_shm::{Bells, Door};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

type R<T> = Result<T, String>;

fn err<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> String {
    move |e| format!("{what}: {e:?}")
}

/// The phase number that tells the agents to exit.
const STOP: u32 = u32::MAX;
/// A barrier that sees no reply for this long fails the run (every loop ends by itself).
const STALL: Duration = Duration::from_secs(20);

/// An agent: wake, read the phase, touch the working set, reply, ring the world; until STOP.
fn agent(name: &str, slot: u32, n: usize, touch_kb: usize, up: Up) -> R<()> {
    let env = MissionEnv::new(name).map_err(err("env"))?;
    let deadline = Instant::now() + Duration::from_secs(60);
    let node = hgmp_shm::node(&env, &format!("agent-{slot}")).map_err(err("node"))?;
    let phase = hgmp_shm::open_pubsub::<Phase>(&node, &env, "phase", deadline)
        .map_err(err("phase"))?
        .subscriber_builder()
        .create()
        .map_err(err("phase subscriber"))?;
    let up = match up {
        Up::Slots => {
            hgmp_shm::open_pubsub::<ToWorld>(&node, &env, &format!("lockstep/up/{slot}"), deadline)
        }
        Up::One => hgmp_shm::open_pubsub::<ToWorld>(&node, &env, "lockstep/up", deadline),
        Up::Shards => hgmp_shm::open_up(&node, &env, slot, n, deadline),
    }
    .map_err(err("up"))?
    .publisher_builder()
    .create()
    .map_err(err("up publisher"))?;
    let bells = Bells::open(&env, deadline).map_err(err("bells"))?;
    let mut waiter = bells.waiter(Door::Slot(slot));
    let mut work = vec![0u32; touch_kb * 256];
    let reply = |tick: u32, phase: u32| -> R<()> {
        let mut m = ToWorld::new(Header::new(0, tick, slot, 0));
        m.pid_or_phase = phase;
        up.send_copy(m).map_err(err("send"))?;
        bells.ring(Door::World);
        Ok(())
    };
    reply(0, 0)?; // joined
    loop {
        let mut got = false;
        while let Some(s) = phase.receive().map_err(err("receive"))? {
            got = true;
            let p = *s.payload();
            if p.phase == STOP {
                return Ok(());
            }
            // Once a tick, where a mission's agents do their work (the fused phases 2-3).
            for w in work.iter_mut().step_by(16).filter(|_| p.phase == 2) {
                *w = w.wrapping_add(p.header.tick);
            }
            reply(p.header.tick, p.phase)?;
        }
        if !got {
            waiter.wait(Duration::from_millis(100));
        }
    }
}

/// Machine-wide CPU jiffies (busy, total) and context switches, from /proc/stat.
fn machine() -> (u64, u64, u64) {
    let text = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let mut out = (0, 0, 0);
    for line in text.lines() {
        let mut f = line.split_whitespace();
        match f.next() {
            Some("cpu") => {
                let v: Vec<u64> = f.filter_map(|x| x.parse().ok()).collect();
                let idle = v.get(3).copied().unwrap_or(0) + v.get(4).copied().unwrap_or(0);
                let total: u64 = v.iter().sum();
                out.0 = total - idle;
                out.1 = total;
            }
            Some("ctxt") => out.2 = f.next().and_then(|x| x.parse().ok()).unwrap_or(0),
            _ => {}
        }
    }
    out
}

/// One run's figures.
struct Run {
    ticks_per_s: f64,
    /// CPU of the whole machine per tick, ms (both CPUs: up to 2 x the tick's wall time).
    cpu_ms: f64,
    ctx: f64,
}

/// The world's side of one run with `n` agents.
/// Which `up` the agents reply on.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Up {
    Shards,
    One,
    Slots,
}

impl Up {
    fn parse(s: &str) -> Option<Up> {
        match s {
            "shards" => Some(Up::Shards),
            "one" => Some(Up::One),
            "slots" => Some(Up::Slots),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Up::Shards => "shards",
            Up::One => "one",
            Up::Slots => "slots",
        }
    }
}

fn world(n: usize, ticks: u32, touch_kb: usize, up: Up) -> R<Run> {
    let env = MissionEnv::new(&hgmp_shm::unique_name()).map_err(err("env"))?;
    let out = (|| {
        let node = hgmp_shm::node(&env, "world").map_err(err("node"))?;
        let sizes = Sizes {
            agents: n,
            hunters: n,
            gatherers: 0,
        };
        let svcs = hgmp_shm::create(&node, &env, sizes).map_err(err("services"))?;
        let phase = svcs
            .phase
            .publisher_builder()
            .create()
            .map_err(err("phase"))?;
        // `up=slots`: a reply service per agent, of which the barrier reads those still due;
        // `up=one`: one for everyone.
        let mut per_slot = Vec::new();
        let mut subs = Vec::new();
        let (count, senders) = match up {
            Up::Slots => (n, 1),
            Up::One => (1, n),
            Up::Shards => (0, 0),
        };
        for slot in 0..count {
            let name = if up == Up::One {
                env.service("lockstep/up")
            } else {
                env.service(&format!("lockstep/up/{slot}"))
            };
            let f = node
                .service_builder(&name.map_err(err("name"))?)
                .publish_subscribe::<ToWorld>()
                .max_publishers(senders)
                .max_nodes(n + 2)
                .max_subscribers(1)
                .subscriber_max_buffer_size(8)
                .enable_safe_overflow(true)
                .create()
                .map_err(err("up/slot"))?;
            subs.push(
                f.subscriber_builder()
                    .create()
                    .map_err(err("up/slot sub"))?,
            );
            per_slot.push(f);
        }
        let shards = hgmp_shm::UpSub::create(&svcs.up).map_err(err("up"))?;
        let mut waiter = svcs.bells.waiter(Door::World);
        let exe = std::env::current_exe().map_err(err("current_exe"))?;
        let mut kids: Vec<Child> = Vec::with_capacity(n);
        let result = (|| {
            for slot in 0..n {
                kids.push(
                    Command::new(&exe)
                        .args(["child", &env.name, &slot.to_string(), &touch_kb.to_string()])
                        .args([up.name(), &n.to_string()])
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .spawn()
                        .map_err(err("spawn"))?,
                );
            }
            let mut due = vec![true; n];
            let mut barrier = |tick: u32, p: u32| -> R<()> {
                let mut got = 0;
                let mut last = Instant::now();
                due.fill(true);
                while got < n {
                    let mut any = false;
                    let mut take = |m: &ToWorld, due: &mut [bool]| {
                        let slot = m.header.sender as usize;
                        if m.header.tick == tick && m.pid_or_phase == p && due[slot] {
                            due[slot] = false;
                            got += 1;
                            any = true;
                        }
                    };
                    if up == Up::Slots {
                        for (slot, sub) in subs.iter().enumerate() {
                            if !due[slot] {
                                continue;
                            }
                            while let Some(s) = sub.receive().map_err(err("receive"))? {
                                take(s.payload(), &mut due);
                            }
                        }
                    } else if up == Up::One {
                        while let Some(s) = subs[0].receive().map_err(err("receive"))? {
                            take(s.payload(), &mut due);
                        }
                    } else {
                        while let Some(s) = shards.receive().map_err(err("receive"))? {
                            take(s.payload(), &mut due);
                        }
                    }
                    if any {
                        last = Instant::now();
                    } else if last.elapsed() > STALL {
                        return Err(format!("tick {tick} phase {p}: {got} of {n} replies"));
                    } else {
                        waiter.wait(Duration::from_millis(50));
                    }
                }
                Ok(())
            };
            barrier(0, 0)?; // everyone joined
            let signal = |tick: u32, p: u32| -> R<()> {
                phase
                    .send_copy(Phase {
                        header: Header::new(0, tick, hgmp_proto::header::WORLD, 0),
                        phase: p,
                        items: 0,
                    })
                    .map_err(err("send"))?;
                if svcs.bells.broadcast() {
                    svcs.bells.ring(Door::Everyone);
                } else {
                    (0..n as u32).for_each(|s| svcs.bells.ring(Door::Slot(s)));
                }
                Ok(())
            };
            let m0 = machine();
            let t0 = Instant::now();
            for tick in 1..=ticks {
                for p in [1, 2] {
                    signal(tick, p)?;
                    barrier(tick, p)?;
                }
            }
            let wall = t0.elapsed().as_secs_f64();
            let m1 = machine();
            signal(ticks + 1, STOP)?;
            let busy = (m1.0 - m0.0) as f64 / (m1.1 - m0.1).max(1) as f64;
            let cpus = std::thread::available_parallelism().map_or(1, |c| c.get()) as f64;
            Ok(Run {
                ticks_per_s: f64::from(ticks) / wall,
                cpu_ms: busy * cpus * wall * 1000.0 / f64::from(ticks),
                ctx: (m1.2 - m0.2) as f64 / f64::from(ticks),
            })
        })();
        let end = Instant::now() + Duration::from_secs(10);
        for k in &mut kids {
            while matches!(k.try_wait(), Ok(None)) && Instant::now() < end {
                std::thread::sleep(Duration::from_millis(5));
            }
            let _ = k.kill();
            let _ = k.wait();
        }
        result
    })();
    env.cleanup();
    out
}

fn list(arg: Option<&str>, default: &[usize]) -> R<Vec<usize>> {
    match arg {
        None => Ok(default.to_vec()),
        Some(s) => s
            .split(',')
            .map(|x| x.parse().map_err(|_| format!("not a number: {x}")))
            .collect(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("child") {
        let (name, slot, touch) = (&args[1], &args[2], &args[3]);
        let up = args.get(4).and_then(|a| Up::parse(a)).unwrap_or(Up::Shards);
        let n = args.get(5).and_then(|a| a.parse().ok()).unwrap_or(1);
        let r = agent(
            name,
            slot.parse().unwrap_or(0),
            n,
            touch.parse().unwrap_or(0),
            up,
        );
        if let Err(e) = r {
            eprintln!("lockstep agent {slot}: {e}");
            std::process::exit(1);
        }
        return;
    }
    let get = |k: &str| {
        args.iter()
            .find_map(|a| a.strip_prefix(&format!("{k}=")).map(str::to_owned))
    };
    let run = || -> R<()> {
        let agents = list(get("agents").as_deref(), &[6, 96, 192, 500])?;
        let touch = list(get("touch").as_deref(), &[0, 352])?;
        let ticks: u32 = get("ticks").map_or(Ok(200), |t| t.parse().map_err(err("ticks")))?;
        let runs = list(get("runs").as_deref(), &[3])?[0].max(1);
        let ups: Vec<Up> = get("up")
            .unwrap_or_else(|| "shards".into())
            .split(',')
            .map(|u| Up::parse(u).ok_or(format!("up={u}: shards, one or slots")))
            .collect::<R<_>>()?;
        println!(
            "hgmp-ipc lockstep floor: two phases a tick, {ticks} ticks, median of {runs} runs, \
             {} CPUs",
            std::thread::available_parallelism().map_or(1, |c| c.get())
        );
        println!(
            "| agents | touch KB | up | ticks/s | CPU ms / tick | CPU us / agent / tick | ctx sw / tick |"
        );
        println!("|---|---|---|---|---|---|---|");
        for &n in &agents {
            for &kb in &touch {
                for up in &ups {
                    let mut rs: Vec<Run> = (0..runs)
                        .map(|_| world(n, ticks, kb, *up))
                        .collect::<R<_>>()?;
                    rs.sort_by(|a, b| a.ticks_per_s.total_cmp(&b.ticks_per_s));
                    let m = &rs[rs.len() / 2];
                    println!(
                        "| {n} | {kb} | {} | {:.0} | {:.2} | {:.1} | {:.0} |",
                        up.name(),
                        m.ticks_per_s,
                        m.cpu_ms,
                        m.cpu_ms * 1000.0 / n as f64,
                        m.ctx
                    );
                }
            }
        }
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("lockstep: {e}");
        std::process::exit(1);
    }
}
