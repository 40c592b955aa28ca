//! Case a, HGMP's own exchange, through the agent's code: the hunter asks with
//! `agent::request_over` (what `IpcPeers::request` runs), the gatherer answers with
//! `agent::serve_requests` (what a gatherer agent runs), over the mission's `gatherer/0`
//! request/response service and the mission's bells (`hgmp_shm::Bells`: a futex word per
//! process). Only the decision is the benchmark's
//! own (`common::decide`), and the gatherer's loop around `serve_requests` (spin, or wait as
//! a gatherer agent does, then look again), which is the agent's loop without the world's
//! phases.

use crate::Side;
use crate::common::{
    GATHERER_SLOT, HUNTER_SLOT, Mode, R, REPLY_TIMEOUT, STOP, decide, err, expect, offer,
};
use crate::kids::{Kid, Pinger, Served, serve_loop};
use hgmp_ipc::agent::{self, GathererLink};
use hgmp_ipc::timings::Timings;
use hgmp_proto::Header;
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use hgmp_shm::{Bells, Door, MissionEnv, Waiter};
use std::time::{Duration, Instant};

/// The gatherer agent's wait between requests (`AgentProcess::run`): polls while they pay,
/// then sleeps at its door (`Waiter::idle`, `Waiter::busy`).
struct AsAgents<'a>(&'a mut Waiter);

impl crate::kids::Sleep for AsAgents<'_> {
    fn sleep(&mut self, t: Duration) {
        self.0.idle(t);
    }
    fn served(&mut self) {
        self.0.busy();
    }
}

/// HGMP's gatherer: the ports of a gatherer agent and its serving of requests.
pub fn child(name: &str, mode: Mode, parent: u32) -> R<()> {
    let env = MissionEnv::new(name).map_err(err("mission"))?;
    let deadline = Instant::now() + Duration::from_secs(10);
    let node = hgmp_shm::node(&env, "gatherer-0").map_err(err("node"))?;
    let rr = hgmp_shm::open_gatherer(&node, &env, 0, deadline).map_err(err("gatherer/0"))?;
    let server: hgmp_shm::RrServer = rr.server_builder().create().map_err(err("server"))?;
    let mut waiter = Bells::open(&env, deadline)
        .map_err(err("bells"))?
        .waiter(Door::Slot(GATHERER_SLOT));
    let hunter =
        hgmp_shm::bell(&node, &env, Door::Slot(HUNTER_SLOT), deadline).map_err(err("bell"))?;
    serve_loop(mode, parent, &mut AsAgents(&mut waiter), || {
        let mut stop = false;
        let served = agent::serve_requests(
            &server,
            env.id,
            GATHERER_SLOT,
            |w, _node| {
                stop |= w.request == STOP;
                w.header.sender == w.hunter
            },
            |_, req| Ok(Some(decide(&req))),
            |_| hunter.ring(),
            &Timings::default(),
        )
        .map_err(err("serving"))?;
        Ok(match (stop, served.requests) {
            (true, _) => Served::Stop,
            (false, 0) => Served::Idle,
            _ => Served::Busy,
        })
    })
}

/// HGMP's hunter: `agent::request_over`, as `IpcPeers::request` calls it.
pub struct Hgmp {
    mission: u64,
    mode: Mode,
    link: GathererLink,
    waiter: Waiter,
    kid: Kid,
}

impl Pinger for Hgmp {
    fn once(&mut self, i: u32) -> R<()> {
        let (req, want) = offer(i);
        let h = Header::new(
            self.mission,
            i,
            HUNTER_SLOT,
            hunter_to_gatherer::kind::REQUEST,
        );
        let (got, _) = agent::request_over(
            &self.link,
            &mut self.waiter,
            h,
            HUNTER_SLOT,
            &req,
            REPLY_TIMEOUT,
            self.mode.spin(),
        );
        expect(i, got, want)
    }

    fn stop(&mut self) {
        // A request of the mission (so that the gatherer looks at it) with no valid number.
        let w = RequestWire {
            header: Header::new(
                self.mission,
                0,
                HUNTER_SLOT,
                hunter_to_gatherer::kind::REQUEST,
            ),
            request: STOP,
            hunter: HUNTER_SLOT,
            ..Default::default()
        };
        let _ = agent::GathererLink::send_raw(&self.link, w);
        self.kid.finish(Duration::from_secs(5));
    }
}

pub fn pinger(side: &Side, mode: Mode) -> R<Hgmp> {
    let svcs = &side.services;
    let client = svcs.gatherers[0]
        .client_builder()
        .create()
        .map_err(err("client"))?;
    let event = svcs.agent_events[GATHERER_SLOT as usize]
        .notifier_builder()
        .create()
        .map_err(err("notifier"))?;
    let gatherer = hgmp_shm::Bell::new(svcs.bells.clone(), Door::Slot(GATHERER_SLOT), Some(event));
    let waiter = svcs.bells.waiter(Door::Slot(HUNTER_SLOT));
    let kid = Kid::spawn(&["hgmp", mode.name(), &side.env.name])?;
    Ok(Hgmp {
        mission: side.env.id,
        mode,
        link: GathererLink::new(client, gatherer),
        waiter,
        kid,
    })
}
