//! A hostile Zenoh peer for tests (feature `fixtures`): it connects to a running mission's
//! world's host as one more client (no cooperation from the mission's processes), asks for the
//! mission file as a bridge would, and then, until the mission ends, sends what an honest
//! bridge never would, on the mission's own keys:
//!
//! - **wrong sender**: a frame on `up/<slot>` that speaks for another slot, a frame for a slot
//!   whose agent is on the world's host, a request on `gatherer/<j>/<slot>` that names another
//!   hunter, gatherers' peer messages that speak for another slot or another gatherer, keys
//!   with no slot (`up/x`, a liveliness token `alive/agent/x/...`);
//! - **wrong mission**: well-formed frames and requests of another mission's id;
//! - **malformed**: empty payloads, unknown tags, cut and padded frames, world frames sent up,
//!   an empty slice of peer messages and one whose count promises more than there is;
//! - **another build**: a readiness whose header says another protocol version (the world's
//!   host names such frames once per slot in its log).
//!
//! What it does not send: well-formed frames of this mission for a remote slot under that
//! slot's key (that is speaking for an agent, which only access control stops: see
//! docs/multi-host.md), nor frames on `down` that the world's host would not see. The world's
//! host's bridge refuses all of it and counts it in the report's `invalid_messages`.

use crate::codec::{Frame, Wire};
use crate::keys::Keys;
use crate::{BridgeError, ZenohOpts};
use hgmp_model::messages::Role;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_gatherer::{self, PeerWire};
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire};
use hgmp_proto::header::Header;
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use hgmp_proto::world_to_agent::Phase;
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::qos::CongestionControl;

/// What to attack and how hard.
#[derive(Clone, Debug)]
pub struct Options {
    pub mission: String,
    /// Where the world's host listens (`tcp/HOST:7447`).
    pub zenoh: ZenohOpts,
    /// Time between two rounds (each round: a few messages per slot and per gatherer).
    pub every: Duration,
    /// Give up after this long in any case.
    pub at_most: Duration,
}

/// What the fixture sent.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub rounds: u64,
    /// Puts on `up/*` (every one refused by the world's host).
    pub puts: u64,
    /// Queries on `gatherer/<j>/*` (refused where gatherer `j` runs).
    pub queries: u64,
}

/// Forged frames for `slot`, on its key (all refused).
fn forged_up(mission: u64, slot: usize, slots: usize, tick: u32) -> Vec<Vec<u8>> {
    let other = ((slot + 1) % slots.max(1)) as u32;
    let h = |m: u64, s: u32, k: u16| Header::new(m, tick, s, k);
    let mut step = ToWorld::new(h(mission, other, kind::STEP));
    step.steps_len = 1;
    let wrong = ToWorld::new(h(mission ^ 0x5a5a, slot as u32, kind::STEP));
    let ready = ReadinessWire {
        header: h(mission ^ 1, slot as u32, 0),
        ..Default::default()
    };
    let phase = Frame::Phase(Phase {
        header: h(mission, u32::MAX, 0),
        phase: 2,
        items: 0,
    })
    .to_bytes();
    let mut cut = Frame::Up(Box::new(step)).to_bytes();
    cut.truncate(cut.len() / 2);
    let mut long = Frame::Up(Box::new(wrong)).to_bytes();
    long.push(0);
    let mut old = ReadinessWire {
        header: h(mission, slot as u32, gatherer_to_hunter::kind::READINESS),
        ..Default::default()
    };
    old.header.version = hgmp_proto::PROTOCOL_VERSION.wrapping_sub(1);
    let mut forged = vec![
        Frame::Up(Box::new(step)).to_bytes(),
        Frame::Up(Box::new(wrong)).to_bytes(),
        Frame::Ready(ready).to_bytes(),
        Frame::Ready(old).to_bytes(),
        phase,
        cut,
        long,
        Vec::new(),
        vec![99, 1, 2, 3],
    ];
    forged.extend(forged_peers(mission, slot as u32, other, tick));
    forged
}

/// Forged slices of peer messages on the key of `slot` (all refused): for another slot, of
/// another mission, naming a gatherer that is not the sender's, empty, cut, and a count of
/// more items than there are bytes.
fn forged_peers(mission: u64, slot: u32, other: u32, tick: u32) -> Vec<Vec<u8>> {
    let peer = |m: u64, sender: u32, from: u32| PeerWire {
        header: Header::new(m, tick, sender, gatherer_to_gatherer::kind::PEER),
        from,
        to: 0,
        entries: 1,
        ..Default::default()
    };
    let mut cut = Frame::Peer(vec![peer(mission, slot, 0)]).to_bytes();
    cut.truncate(cut.len() - 3);
    let mut promise = Frame::Peer(vec![]).to_bytes();
    promise[1..5].copy_from_slice(&7u32.to_le_bytes());
    vec![
        Frame::Peer(vec![peer(mission, other, 0)]).to_bytes(),
        Frame::Peer(vec![peer(mission ^ 0x77, slot, 0)]).to_bytes(),
        // No gatherer of the mission has this index.
        Frame::Peer(vec![peer(mission, slot, 1_000_000)]).to_bytes(),
        Frame::Peer(vec![]).to_bytes(),
        cut,
        promise,
    ]
}

/// Forged requests for gatherer `j` from the hunter of `slot` (all refused).
fn forged_requests(mission: u64, slot: usize, hunters: u32, tick: u32) -> Vec<Option<Vec<u8>>> {
    let req = |m: u64, sender: u32, hunter: u32| RequestWire {
        header: Header::new(m, tick, sender, hunter_to_gatherer::kind::REQUEST),
        hunter,
        ..Default::default()
    };
    let me = slot as u32;
    let other = (me + 1) % hunters.max(1);
    let mut cut = req(mission, me, me).to_bytes();
    cut.pop();
    vec![
        Some(req(mission, other, other).to_bytes()),
        Some(req(mission ^ 7, me, me).to_bytes()),
        Some(cut),
        Some(vec![0; 3]),
        None,
    ]
}

/// Attack the mission until its world's token goes (or `at_most`).
pub fn run(opts: &Options) -> Result<Stats, BridgeError> {
    let args = crate::BridgeArgs {
        mission: opts.mission.clone(),
        side: crate::Side::Remote { local: vec![] },
        zenoh: opts.zenoh.clone(),
        join_timeout: Duration::from_secs(20),
        rejoin_for: Duration::ZERO,
    };
    let session = crate::session::open(&args)?;
    let keys = Keys::new(&opts.mission);
    let file = crate::mission::fetch(&session, &keys.mission(), &opts.mission, args.join_timeout)?;
    let params = file.mission()?.params;
    let agents = params.agents();
    let mission = hgmp_proto::mission_id(&opts.mission);
    let world = session
        .liveliness()
        .declare_subscriber(keys.alive("world"))
        .history(true)
        .with(flume_like())
        .wait()
        .map_err(|e| BridgeError::zenoh("watching the world", e))?;
    let _token = session
        .liveliness()
        .declare_token(format!("{}/x/forged", keys.alive("agent")))
        .wait()
        .map_err(|e| BridgeError::zenoh("declaring a token", e))?;
    let mut stats = Stats::default();
    let start = Instant::now();
    let mut seen = false;
    let hunters = agents.iter().filter(|a| a.role == Role::Hunter).count() as u32;
    while start.elapsed() < opts.at_most {
        // Bounded: every event of the world's token so far.
        while let Ok(Some(s)) = world.try_recv() {
            if s.kind() == zenoh::sample::SampleKind::Put {
                seen = true;
            } else if seen {
                return Ok(stats);
            }
        }
        let tick = stats.rounds as u32;
        let mut put = |key: String, b: Vec<u8>| -> Result<(), BridgeError> {
            session
                .put(key, b)
                .congestion_control(CongestionControl::Block)
                .wait()
                .map_err(|e| BridgeError::zenoh("putting", e))?;
            stats.puts += 1;
            Ok(())
        };
        for slot in 0..agents.len() {
            for b in forged_up(mission, slot, agents.len(), tick) {
                put(keys.up(slot), b)?;
            }
        }
        put(format!("{}/up/x", keys_base(&opts.mission)), vec![1])?;
        for g in agents.iter().filter(|a| a.role == Role::Gatherer) {
            for slot in 0..hunters as usize {
                for payload in forged_requests(mission, slot, hunters, tick) {
                    let mut get = session
                        .get(keys.request(g.index, slot))
                        .timeout(Duration::from_millis(200));
                    if let Some(p) = payload {
                        get = get.payload(p);
                    }
                    // The replies are not waited for: none comes.
                    get.callback(|_| {})
                        .wait()
                        .map_err(|e| BridgeError::zenoh("querying", e))?;
                    stats.queries += 1;
                }
            }
        }
        stats.rounds += 1;
        std::thread::sleep(opts.every);
    }
    let _ = session.close().wait();
    Ok(stats)
}

fn keys_base(mission: &str) -> String {
    format!("hgmp/{mission}")
}

/// A FIFO channel handler for the world's token events.
fn flume_like() -> zenoh::handlers::FifoChannel {
    zenoh::handlers::FifoChannel::new(64)
}
