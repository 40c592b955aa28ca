//! `hgmp world`: a whole mission as the world server, from its name and config to its report.
//! `serve` opens the mission (its file, name lock and services), then is a short loop that
//! carries out the steps of the world's life (`life.rs`) over the transport and the engine.

use super::life::{Books, Event, Life, Step};
use super::{IpcWorld, Loss, Miss, Refused};
use crate::error::IpcError;
use crate::supervise::{self, Supervisor};
use crate::timings::{self, Timings};
use hgmp_config::Runtime;
use hgmp_model::messages::AgentId;
use hgmp_model::metrics::Report;
use hgmp_model::world::World;
use hgmp_shm::MissionLock;
use hgmp_shm::{MissionEnv, MissionFile};
use std::time::Duration;
use tracing::info;

/// What `hgmp world` needs.
#[derive(Clone, Debug)]
pub struct WorldArgs {
    pub mission: String,
    pub config: Option<std::path::PathBuf>,
    pub overrides: Vec<String>,
    /// Started by a launcher (`supervise`): read its lines on standard input (an agent's
    /// process exited, stop; its input closing means it is gone), print ready, started, losses
    /// and rejoins on standard output.
    pub launched: bool,
    /// Also wait for the launcher's `go` before every tick (it plays faults and restarts).
    pub supervised: bool,
    /// Measure where the time goes (`timings`): the outcome then has the mission's book.
    pub timings: bool,
    /// The agents that join from other hosts, through the bridge (`hgmp-bridge`) the caller
    /// starts: what it says of them in the bells file (`hgmp_shm::Away`) counts.
    pub remote: Vec<hgmp_model::messages::AgentId>,
}

/// What a world process produced.
pub struct WorldOutcome {
    /// Why the mission stopped before its end (the report is then marked incomplete).
    pub failure: Option<IpcError>,
    /// The launcher that started the world is gone (its input closed).
    pub launcher_gone: bool,
    pub losses: Vec<Loss>,
    pub params: hgmp_model::params::Params,
    pub report: Report,
    pub digests: String,
    pub misses: Vec<Miss>,
    /// With `WorldArgs::timings`: the world's and every agent's measurements.
    pub timings: Option<timings::Book>,
}

/// Run a whole mission as the world server: take the mission's name, write the mission file,
/// create the services, wait for the agents, tick to the end, tell the agents to stop.
/// `on_tick` sees every tick (progress).
pub fn serve(args: &WorldArgs, mut on_tick: impl FnMut(&World)) -> Result<WorldOutcome, IpcError> {
    let env = MissionEnv::new(&args.mission)?;
    let book = Timings::new(args.timings);
    book.mark("world_start");
    let Opened {
        mut world,
        params,
        runtime,
        mut transport,
        lock,
    } = open(args, &env, &book)?;
    info!(mission = %args.mission, agents = world.agents().count(), "waiting for agents");
    let mut life = Life::new(args.launched);
    let mut digests = String::new();
    let mut last_tick = None;
    let unreported = loop {
        let Some(step) = life.poll_step() else {
            break false;
        };
        let event = match step {
            Step::Say(line) => {
                supervise::say(&line, None);
                continue;
            }
            Step::Mark(what) => {
                book.mark(what);
                continue;
            }
            Step::AwaitJoins => Event::Joined(
                transport.wait_for_joins(Duration::from_millis(runtime.join_timeout_ms)),
            ),
            Step::Start => Event::Started(transport.start()),
            Step::Run => {
                let result = run(&mut world, &mut transport, |w| {
                    digests.push_str(&hgmp_engine::digest_line(w));
                    on_tick(w);
                    book.tick_done(&mut last_tick);
                });
                Event::Ran {
                    result,
                    tick: world.tick(),
                }
            }
            Step::Abort { tick } => {
                let _ = transport.abort(tick);
                continue;
            }
            Step::Leave { unreported } => break unreported,
        };
        life.handle(event);
    };
    let (books, launcher_gone) = leave(transport, unreported);
    let timings = timings_book(&book, &env, last_tick);
    env.cleanup();
    drop(lock);
    let ended = life.conclude(&mut world, &books)?;
    Ok(WorldOutcome {
        failure: ended.failure,
        launcher_gone,
        params,
        report: ended.report,
        digests,
        misses: books.misses,
        losses: books.losses,
        timings,
    })
}

/// The engine's tick loop over the transport; a stop from outside (a signal, the launcher)
/// says so.
fn run(
    world: &mut World,
    transport: &mut IpcWorld,
    on_tick: impl FnMut(&World),
) -> Result<Box<Report>, IpcError> {
    hgmp_engine::run(world, transport, on_tick)
        .map(Box::new)
        .map_err(|e| match transport.stopped() {
            Some(why) => IpcError::Stopped(why.to_string()),
            None => IpcError::Engine(e),
        })
}

/// With `--timings`: the world's book, its last tick marked, with every agent's.
fn timings_book(book: &Timings, env: &MissionEnv, last_tick: Option<u64>) -> Option<timings::Book> {
    book.is_on().then(|| {
        if let Some(at) = last_tick {
            book.mark_at("last_tick", at);
        }
        let mut all = book.take();
        timings::gather_books(&env.dir, &mut all);
        all
    })
}

/// A mission opened by its world: the model, the name taken, the services made.
struct Opened {
    world: World,
    params: hgmp_model::params::Params,
    runtime: Runtime,
    transport: IpcWorld,
    /// The mission's name is this world's until this is dropped.
    lock: MissionLock,
}

/// Read the config, build the model, take the mission's name, clear what a crashed earlier run
/// left, create the services and write the mission file (agents wait for it).
fn open(args: &WorldArgs, env: &MissionEnv, book: &Timings) -> Result<Opened, IpcError> {
    let config_text = match &args.config {
        Some(p) => hgmp_config::files::read_text(p, hgmp_config::files::CONFIG)
            .map_err(|e| IpcError::io(format!("reading {}", p.display()), e))?,
        None => String::new(),
    };
    let base_dir = hgmp_shm::base_dir_of(args.config.as_deref());
    let me = hgmp_shm::ProcId::me();
    let file = MissionFile {
        name: args.mission.clone(),
        config_text,
        base_dir,
        overrides: args.overrides.clone(),
        world_pid: me.pid,
        world_start: me.start,
        timings: args.timings,
    };
    let mission = file.mission()?;
    let mut world = World::new(&mission.params)?;
    world.check_every_tick(true);
    debug_assert_eq!(world.agents().collect::<Vec<_>>(), mission.params.agents());
    // The name is this world's before anything of the mission is touched: a second world of
    // a running mission's name is refused here and harms nothing.
    let lock = MissionLock::acquire(&hgmp_shm::runtime_root(), &args.mission)?;
    // A crashed earlier run of the same name may have left files behind, and dead missions of
    // other names theirs (a world killed with its launcher).
    env.cleanup();
    for swept in hgmp_shm::sweep(&hgmp_shm::runtime_root()).removed {
        info!(mission = %swept.mission, paths = swept.paths.len(), "removed what a dead mission left");
    }
    std::fs::create_dir_all(&env.dir)
        .map_err(|e| IpcError::io(format!("creating {}", env.dir.display()), e))?;
    let rt = mission.runtime;
    let mut transport = IpcWorld::create(
        env,
        &world,
        Duration::from_millis(rt.phase_deadline_ms),
        Duration::from_micros(rt.spin_us),
        rt.fuse_phases,
    )?;
    transport.join_timeout = Duration::from_millis(rt.join_timeout_ms);
    transport.timings = book.clone();
    let remote: Vec<usize> = args
        .remote
        .iter()
        .filter_map(|a| mission.params.slot_of(*a).map(|s| s as usize))
        .collect();
    transport.bridged(&remote);
    if args.launched || args.supervised {
        transport.supervise(
            Supervisor::stdio(args.supervised),
            Duration::from_millis(rt.join_timeout_ms),
        );
    }
    env.write_mission(&file)?;
    Ok(Opened {
        world,
        params: mission.params,
        runtime: rt,
        transport,
        lock,
    })
}

/// Take the transport's books (with the losses the model has not heard of, if `unreported`),
/// and let the agents go before the mission's files are removed. Whether the launcher is gone.
fn leave(mut transport: IpcWorld, unreported: bool) -> (Books, bool) {
    let books = Books {
        unreported: if unreported {
            let lost = transport.roster.take_lost();
            let how = |a: AgentId| {
                let how = transport.roster.last_loss_of(a).map_or("", |l| l.how);
                super::planned::noticed(how)
            };
            lost.into_iter().map(|a| (a, how(a))).collect()
        } else {
            Vec::new()
        },
        misses: std::mem::take(&mut transport.roster.misses),
        losses: std::mem::take(&mut transport.roster.losses),
        unanswered: std::mem::take(&mut transport.roster.unanswered),
        late: std::mem::take(&mut transport.late),
        refused: refused(&mut transport),
        refused_in_report: transport.refused_told.get(),
    };
    let launcher_gone = transport.launcher_gone();
    transport.wait_for_agents_to_leave(Duration::from_secs(2));
    (books, launcher_gone)
}

/// What was refused and from whom; a stranger's pid as iceoryx2 knows it (its node may be gone:
/// then as its JOIN said).
fn refused(transport: &mut IpcWorld) -> Refused {
    let mut world = std::mem::take(&mut transport.refusals);
    for node in world.strangers() {
        if let Some(pid) = hgmp_shm::pid_of_node(transport.node.config(), node) {
            world.set_pid(node, pid);
        }
    }
    Refused {
        world,
        agents: transport.roster.refused_by(),
        bridge: transport.away.refused(),
    }
}
