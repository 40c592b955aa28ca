//! `hgmp world`: a whole mission as the world server, from its name and config to its report.

use super::{IpcWorld, Loss, Miss};
use crate::error::IpcError;
use crate::supervise::{self, Supervisor, WorldLine};
use crate::timings::{self, Timings};
use hgmp_model::metrics::Report;
use hgmp_model::world::World;
use hgmp_shm::{MissionEnv, MissionFile};
use std::time::Duration;
use tracing::{info, warn};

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
    /// What this process's bridge to other hosts tells the world (the same handle as the
    /// bridge's; an unused one without a bridge).
    pub away: hgmp_shm::Away,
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
    let _lock = hgmp_shm::MissionLock::acquire(&hgmp_shm::runtime_root(), &args.mission)?;
    // A crashed earlier run of the same name may have left files behind.
    env.cleanup();
    std::fs::create_dir_all(&env.dir)
        .map_err(|e| IpcError::io(format!("creating {}", env.dir.display()), e))?;
    let rt = mission.runtime;
    let mut transport = IpcWorld::create(
        &env,
        &world,
        Duration::from_millis(rt.phase_deadline_ms),
        Duration::from_micros(rt.spin_us),
        rt.fuse_phases,
    )?;
    transport.join_timeout = Duration::from_millis(rt.join_timeout_ms);
    transport.timings = book.clone();
    transport.away = args.away.clone();
    if args.launched || args.supervised {
        transport.supervise(
            Supervisor::stdio(args.supervised),
            Duration::from_millis(rt.join_timeout_ms),
        );
    }
    env.write_mission(&file)?;
    if args.launched {
        supervise::say(&WorldLine::Ready, None);
    }
    info!(mission = %args.mission, agents = world.agents().count(), "waiting for agents");
    let mut digests = String::new();
    let mut last_tick = None;
    let ran = (|| {
        transport.wait_for_joins(Duration::from_millis(rt.join_timeout_ms))?;
        book.mark("joined");
        if args.launched {
            supervise::say(&WorldLine::Started, None);
        }
        transport.start()?;
        hgmp_engine::run(&mut world, &mut transport, |w| {
            digests.push_str(&hgmp_engine::digest_line(w));
            on_tick(w);
            book.tick_done(&mut last_tick);
        })
        .map_err(|e| match transport.stopped() {
            Some(why) => IpcError::Stopped(why.to_string()),
            None => IpcError::Engine(e),
        })
    })();
    if ran.is_err() {
        // Tell the agents to leave rather than wait for a world that is gone.
        let _ = transport.abort(world.tick());
    }
    // Losses seen after the engine last asked (the one that ended it, when every agent was
    // lost at the start of a tick): the model hears of them before its report is taken.
    let unreported = if ran.is_err() {
        transport.roster.take_lost()
    } else {
        Vec::new()
    };
    let misses = std::mem::take(&mut transport.roster.misses);
    let losses = std::mem::take(&mut transport.roster.losses);
    let recoveries = std::mem::take(&mut transport.recoveries);
    let unanswered = std::mem::take(&mut transport.roster.unanswered);
    let launcher_gone = transport.launcher_gone();
    // Let the agents go before removing the mission's files.
    transport.wait_for_agents_to_leave(Duration::from_secs(2));
    drop(transport);
    let timings = book.is_on().then(|| {
        if let Some(at) = last_tick {
            book.mark_at("last_tick", at);
        }
        let mut all = book.take();
        timings::gather_books(&env.dir, &mut all);
        all
    });
    env.cleanup();
    let (mut report, failure) = match ran {
        Ok(r) => (r, None),
        // Nothing ran: no report to keep.
        Err(e) if world.tick() == 0 => return Err(e),
        Err(e) => {
            // What was measured so far is still a report: marked incomplete.
            warn!(tick = world.tick(), "mission interrupted: {e}");
            for id in unreported {
                world.handle_agent_lost(id);
            }
            let mut r = world.report();
            r.complete = false;
            (r, Some(e))
        }
    };
    report.faults.detections = losses
        .iter()
        .map(|l| hgmp_model::metrics::Detection {
            agent: l.agent.to_string(),
            tick: l.tick,
            how: l.how.to_owned(),
            after_ticks: None,
            after_ms: None,
        })
        .collect();
    report.faults.detected = report.faults.detections.len() as u32;
    report.faults.recoveries = recoveries;
    report.degraded = crate::degraded::reasons(
        failure.as_ref().map(|e| (world.tick(), e.to_string())),
        &losses,
        &misses,
        &unanswered,
        &report.faults.recoveries,
    );
    info!(
        gathered = report.mission.gathered,
        ticks = report.mission.ticks,
        complete = report.complete,
        "mission ended"
    );
    Ok(WorldOutcome {
        failure,
        launcher_gone,
        params: mission.params,
        report,
        digests,
        misses,
        losses,
        timings,
    })
}
