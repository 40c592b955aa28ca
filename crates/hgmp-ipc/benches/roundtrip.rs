//! Round trip of one offer and its reply between two processes, three ways, each in a blocking
//! and in a bounded spin-then-block waiting mode:
//!
//! - `hgmp`: HGMP's own exchange. A hunter (this process) sends a real `RequestWire` offer over
//!   the mission's `gatherer/0` request/response service and notifies the gatherer's `ev/1`; the
//!   gatherer (a child process) checks and decodes it with `convert::request_from_wire`, answers
//!   (accept if its share is at least 0.5), encodes with `convert::response_to_wire` and notifies
//!   the hunter's `ev/0`; the hunter decodes with `convert::response_from_wire`. Services, ports
//!   and waits are the ones `hgmp_ipc::agent` uses (`services::create`, `open_gatherer`,
//!   `notifier`, `listener`, `block`).
//! - `raw`: iceoryx2 request/response ping-pong of a `u64` with the same waiting strategy (an
//!   event service per side, `Listener::timed_wait`).
//! - `socket`: the same exchange (same message sizes, same checks and conversions) over a Unix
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

use hdrhistogram::Histogram;
use hgmp_ipc::env::{self, MissionEnv};
use hgmp_ipc::services::{self, S, Sizes};
use hgmp_model::messages::{GathererResponse, HunterRequest};
use hgmp_proto::Header;
use hgmp_proto::convert::{self, Expect};
use hgmp_proto::gatherer_to_hunter::{self, ResponseWire};
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use std::fmt::Debug;
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long a spinning side polls before it blocks.
const SPIN: Duration = Duration::from_micros(20);
/// A reply that takes longer than this is an error.
const REPLY_TIMEOUT: Duration = Duration::from_secs(5);
/// How long a blocked child waits before it checks that its parent is still there.
const IDLE_BLOCK: Duration = Duration::from_millis(100);
/// A request that tells a child to exit (never a valid request number).
const STOP: u32 = 0xdead;
/// Hunter slot 0 and gatherer slot 1, as in a mission of one hunter and one gatherer.
const HUNTER_SLOT: u32 = 0;
const GATHERER_SLOT: u32 = 1;
const REQ_LEN: usize = 48;
const RESP_LEN: usize = 40;

type R<T> = Result<T, String>;

fn err<E: Debug>(what: &str) -> impl FnOnce(E) -> String + '_ {
    move |e| format!("{what}: {e:?}")
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Block,
    Spin,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Block => "block",
            Mode::Spin => "spin",
        }
    }

    fn parse(s: &str) -> Mode {
        if s == "spin" { Mode::Spin } else { Mode::Block }
    }
}

/// Poll until `poll` gives a value: in spin mode for up to `SPIN` without a system call, then
/// (and in blocking mode at once) alternating with `block`.
fn wait_for<T>(
    mode: Mode,
    what: &str,
    mut poll: impl FnMut() -> R<Option<T>>,
    mut block: impl FnMut(),
) -> R<T> {
    let start = Instant::now();
    let spin_end = if mode == Mode::Spin {
        start + SPIN
    } else {
        start
    };
    loop {
        if let Some(v) = poll()? {
            return Ok(v);
        }
        let now = Instant::now();
        if now < spin_end {
            std::hint::spin_loop();
            continue;
        }
        if now - start > REPLY_TIMEOUT {
            return Err(format!("{what}: no reply within {REPLY_TIMEOUT:?}"));
        }
        block();
    }
}

/// The offer of iteration `i` and the answer the gatherer must give to it.
fn offer(i: u32) -> (HunterRequest, GathererResponse) {
    let share = (i % 101) as f64 / 100.0;
    let req = HunterRequest::Offer {
        task: i % 50,
        share_gatherer: share,
        index: (i % 3) as u8,
    };
    (req, decide(&req))
}

/// The gatherer's answer (independent of `hgmp_model::gatherer`): accept a share >= 0.5.
fn decide(req: &HunterRequest) -> GathererResponse {
    match *req {
        HunterRequest::Offer { share_gatherer, .. } if share_gatherer >= 0.5 => {
            GathererResponse::Accept
        }
        HunterRequest::Offer { .. } => GathererResponse::Reject,
        HunterRequest::BidRequest { .. } => GathererResponse::Bid(0.5),
        HunterRequest::Award { .. } | HunterRequest::Regret { .. } => GathererResponse::Ack,
    }
}

/// The gatherer's side of HGMP's exchange: check, decode, decide, encode.
fn serve(mission: u64, w: &RequestWire) -> ResponseWire {
    let ok = convert::check(
        &w.header,
        Expect {
            mission,
            kind: hunter_to_gatherer::kind::REQUEST,
            tick: None,
        },
    )
    .is_ok()
        && w.header.sender == w.hunter;
    let resp = if ok {
        convert::request_from_wire(w).ok().map(|r| decide(&r))
    } else {
        None
    };
    let h = Header::new(
        mission,
        w.header.tick,
        GATHERER_SLOT,
        gatherer_to_hunter::kind::RESPONSE,
    );
    convert::response_to_wire(h, w.hunter, resp.as_ref())
}

/// The hunter's side: the request of iteration `i` on the wire.
fn request(mission: u64, i: u32) -> (RequestWire, GathererResponse) {
    let (req, want) = offer(i);
    let h = Header::new(mission, i, HUNTER_SLOT, hunter_to_gatherer::kind::REQUEST);
    (convert::request_to_wire(h, HUNTER_SLOT, &req), want)
}

/// The hunter checks and decodes the reply of iteration `i`.
fn check_reply(mission: u64, i: u32, w: &ResponseWire, want: GathererResponse) -> R<()> {
    convert::check(
        &w.header,
        Expect {
            mission,
            kind: gatherer_to_hunter::kind::RESPONSE,
            tick: Some(i),
        },
    )
    .map_err(err("reply header"))?;
    if w.hunter != HUNTER_SLOT {
        return Err(format!("reply for hunter {}", w.hunter));
    }
    match convert::response_from_wire(w).map_err(err("decoding the reply"))? {
        Some(got) if got == want => Ok(()),
        got => Err(format!("iteration {i}: reply {got:?}, expected {want:?}")),
    }
}

// ---- the socket's byte format: the same fields as the wire types, little-endian -------------

fn header_bytes(h: &Header, b: &mut [u8]) {
    b[0..8].copy_from_slice(&h.mission.to_le_bytes());
    b[8..12].copy_from_slice(&h.tick.to_le_bytes());
    b[12..16].copy_from_slice(&h.sender.to_le_bytes());
    b[16..18].copy_from_slice(&h.version.to_le_bytes());
    b[18..20].copy_from_slice(&h.kind.to_le_bytes());
    b[20..24].copy_from_slice(&h._reserved.to_le_bytes());
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn header_from(b: &[u8]) -> Header {
    Header {
        mission: u64_at(b, 0),
        tick: u32_at(b, 8),
        sender: u32_at(b, 12),
        version: u16::from_le_bytes([b[16], b[17]]),
        kind: u16::from_le_bytes([b[18], b[19]]),
        _reserved: u32_at(b, 20),
    }
}

fn request_bytes(w: &RequestWire) -> [u8; REQ_LEN] {
    let mut b = [0u8; REQ_LEN];
    header_bytes(&w.header, &mut b);
    b[24..28].copy_from_slice(&w.request.to_le_bytes());
    b[28..32].copy_from_slice(&w.hunter.to_le_bytes());
    b[32..36].copy_from_slice(&w.task.to_le_bytes());
    b[36..40].copy_from_slice(&w.index.to_le_bytes());
    b[40..48].copy_from_slice(&w.share_gatherer.to_le_bytes());
    b
}

fn request_from(b: &[u8; REQ_LEN]) -> RequestWire {
    RequestWire {
        header: header_from(b),
        request: u32_at(b, 24),
        hunter: u32_at(b, 28),
        task: u32_at(b, 32),
        index: u32_at(b, 36),
        share_gatherer: f64::from_bits(u64_at(b, 40)),
    }
}

fn response_bytes(w: &ResponseWire) -> [u8; RESP_LEN] {
    let mut b = [0u8; RESP_LEN];
    header_bytes(&w.header, &mut b);
    b[24..28].copy_from_slice(&w.response.to_le_bytes());
    b[28..32].copy_from_slice(&w.hunter.to_le_bytes());
    b[32..40].copy_from_slice(&w.bid.to_le_bytes());
    b
}

fn response_from(b: &[u8; RESP_LEN]) -> ResponseWire {
    ResponseWire {
        header: header_from(b),
        response: u32_at(b, 24),
        hunter: u32_at(b, 28),
        bid: f64::from_bits(u64_at(b, 32)),
    }
}

/// Read exactly `buf.len()` bytes; `Ok(false)` on end of stream. In spin mode the socket is
/// non-blocking: poll for up to `SPIN`, then read the rest blocking.
fn read_msg(s: &mut UnixStream, buf: &mut [u8], mode: Mode) -> R<bool> {
    let mut filled = 0;
    let start = Instant::now();
    // A blocking socket never says WouldBlock; a non-blocking one in blocking mode would block
    // at once.
    let budget = if mode == Mode::Spin {
        SPIN
    } else {
        Duration::ZERO
    };
    while filled < buf.len() {
        match s.read(&mut buf[filled..]) {
            Ok(0) => return Ok(false),
            Ok(n) => filled += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                if start.elapsed() < budget {
                    std::hint::spin_loop();
                    continue;
                }
                s.set_nonblocking(false).map_err(err("blocking"))?;
                let r = s.read_exact(&mut buf[filled..]);
                s.set_nonblocking(true).map_err(err("non-blocking"))?;
                return match r {
                    Ok(()) => Ok(true),
                    Err(e) if e.kind() == ErrorKind::UnexpectedEof => Ok(false),
                    Err(e) => Err(format!("reading: {e}")),
                };
            }
            Err(e) => return Err(format!("reading: {e}")),
        }
    }
    Ok(true)
}

fn write_msg(s: &mut UnixStream, b: &[u8]) -> R<()> {
    // Messages of 40-48 bytes always fit the socket's buffer, also when non-blocking.
    s.write_all(b).map_err(err("writing"))
}

// ---- child processes -------------------------------------------------------------------------

/// The CPU the children are pinned to (`pin=same`: 0, `pin=split`: 1), if any.
static GATHERER_CPU: std::sync::OnceLock<Option<&'static str>> = std::sync::OnceLock::new();

/// Pin this process to CPU 0 with `taskset` (no unsafe code in this workspace).
fn pin_self() -> R<()> {
    let st = Command::new("taskset")
        .args(["-p", "-c", "0", &std::process::id().to_string()])
        .stdout(Stdio::null())
        .status()
        .map_err(err("taskset"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("taskset -p -c 0: {st}"))
    }
}

/// A child process of this benchmark; killed and reaped when dropped.
struct Kid {
    what: String,
    child: Option<Child>,
}

impl Kid {
    fn spawn(args: &[&str]) -> R<Kid> {
        let exe = std::env::current_exe().map_err(err("current_exe"))?;
        let mut cmd = match GATHERER_CPU.get().copied().flatten() {
            // taskset execs the benchmark: the child is still this pid.
            Some(cpu) => {
                let mut c = Command::new("taskset");
                c.arg("-c").arg(cpu).arg(exe);
                c
            }
            None => Command::new(exe),
        };
        let child = cmd
            .arg("child")
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(err("spawning a child"))?;
        Ok(Kid {
            what: args.join(" "),
            child: Some(child),
        })
    }

    fn alive(&mut self) -> bool {
        matches!(self.child.as_mut().map(|c| c.try_wait()), Some(Ok(None)))
    }

    /// Wait up to `grace` for the child to exit by itself, then kill it; reap it either way.
    fn finish(&mut self, grace: Duration) {
        let Some(mut c) = self.child.take() else {
            return;
        };
        let end = Instant::now() + grace;
        loop {
            match c.try_wait() {
                Ok(Some(st)) if st.success() => return,
                Ok(Some(st)) => {
                    eprintln!("child `{}` ended with {st}", self.what);
                    return;
                }
                Ok(None) if Instant::now() < end => std::thread::sleep(Duration::from_millis(2)),
                _ => break,
            }
        }
        eprintln!("child `{}` did not exit; killing it", self.what);
        let _ = c.kill();
        let _ = c.wait();
    }
}

impl Drop for Kid {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Block on a child's listener; false if the parent is gone (the child then exits).
fn child_block(listener: &Listener<S>, parent: u32) -> bool {
    let t = Instant::now();
    let _ = listener.timed_wait(|_| {}, IDLE_BLOCK);
    t.elapsed() < IDLE_BLOCK || std::os::unix::process::parent_id() == parent
}

fn child(args: &[String]) -> R<()> {
    let parent = std::os::unix::process::parent_id();
    let get = |i: usize| args.get(i).map(String::as_str).unwrap_or("");
    let mode = Mode::parse(get(1));
    match get(0) {
        "hgmp" => child_hgmp(get(2), mode, parent),
        "raw" => child_raw(get(2), mode, parent),
        "socket" => child_socket(Path::new(get(2)), mode),
        other => Err(format!("unknown child kind {other:?}")),
    }
}

/// HGMP's gatherer: the ports and the loop of `agent::AgentProcess` (serve every pending
/// request, notify the hunter, block on `ev/<own slot>` when there is nothing to do).
fn child_hgmp(name: &str, mode: Mode, parent: u32) -> R<()> {
    let env = MissionEnv::new(name).map_err(err("mission"))?;
    let deadline = Instant::now() + Duration::from_secs(10);
    let node = services::node(&env, "gatherer-0").map_err(err("node"))?;
    let rr = services::open_gatherer(&node, &env, 0, deadline).map_err(err("gatherer/0"))?;
    let server: services::RrServer = rr.server_builder().create().map_err(err("server"))?;
    let listener = services::listener(&node, &env, &format!("ev/{GATHERER_SLOT}"), deadline)
        .map_err(err("listener"))?;
    let hunter = services::notifier(&node, &env, &format!("ev/{HUNTER_SLOT}"), deadline)
        .map_err(err("notifier"))?;
    let mut idle_since = Instant::now();
    loop {
        if let Some(active) = server.receive().map_err(err("receiving a request"))? {
            let w = *active.payload();
            if w.request == STOP {
                return Ok(());
            }
            let wire = serve(env.id, &w);
            active
                .loan_uninit()
                .map_err(err("loaning a response"))?
                .write_payload(wire)
                .send()
                .map_err(err("sending a response"))?;
            drop(active);
            let _ = hunter.notify();
            idle_since = Instant::now();
            continue;
        }
        if mode == Mode::Spin && idle_since.elapsed() < SPIN {
            std::hint::spin_loop();
            continue;
        }
        if !child_block(&listener, parent) {
            return Err("the parent is gone".into());
        }
    }
}

/// Raw iceoryx2: answer `v` with `v + 1`.
fn child_raw(name: &str, mode: Mode, parent: u32) -> R<()> {
    let env = MissionEnv::new(name).map_err(err("mission"))?;
    let node = NodeBuilder::new()
        .config(&env.config)
        .create::<S>()
        .map_err(err("node"))?;
    let rr = node
        .service_builder(&env.service("raw/rr").map_err(err("name"))?)
        .request_response::<u64, u64>()
        .open()
        .map_err(err("raw/rr"))?;
    let server: Server<S, u64, (), u64, ()> =
        rr.server_builder().create().map_err(err("server"))?;
    let ev_g = node
        .service_builder(&env.service("raw/ev/g").map_err(err("name"))?)
        .event()
        .open()
        .map_err(err("raw/ev/g"))?;
    let ev_h = node
        .service_builder(&env.service("raw/ev/h").map_err(err("name"))?)
        .event()
        .open()
        .map_err(err("raw/ev/h"))?;
    let listener = ev_g.listener_builder().create().map_err(err("listener"))?;
    let notifier = ev_h.notifier_builder().create().map_err(err("notifier"))?;
    let mut idle_since = Instant::now();
    loop {
        if let Some(active) = server.receive().map_err(err("receiving a request"))? {
            let v = *active.payload();
            if v == u64::MAX {
                return Ok(());
            }
            active.send_copy(v + 1).map_err(err("sending a response"))?;
            drop(active);
            let _ = notifier.notify();
            idle_since = Instant::now();
            continue;
        }
        if mode == Mode::Spin && idle_since.elapsed() < SPIN {
            std::hint::spin_loop();
            continue;
        }
        if !child_block(&listener, parent) {
            return Err("the parent is gone".into());
        }
    }
}

/// The socket gatherer: read a request, answer it; exit at end of stream.
fn child_socket(path: &Path, mode: Mode) -> R<()> {
    let mut s = UnixStream::connect(path).map_err(err("connecting"))?;
    if mode == Mode::Spin {
        s.set_nonblocking(true).map_err(err("non-blocking"))?;
    }
    let mut buf = [0u8; REQ_LEN];
    while read_msg(&mut s, &mut buf, mode)? {
        let w = request_from(&buf);
        let wire = serve(w.header.mission, &w);
        write_msg(&mut s, &response_bytes(&wire))?;
    }
    Ok(())
}

// ---- the hunter's side of each case ----------------------------------------------------------

trait Pinger {
    /// One full round trip of iteration `i`, checked.
    fn once(&mut self, i: u32) -> R<()>;
    /// Ask the child to exit, and reap it.
    fn stop(&mut self);
}

/// HGMP's hunter: `IpcPeers::request` of `agent.rs`.
struct Hgmp {
    mission: u64,
    mode: Mode,
    client: services::RrClient,
    gatherer: Notifier<S>,
    listener: Listener<S>,
    kid: Kid,
}

impl Pinger for Hgmp {
    fn once(&mut self, i: u32) -> R<()> {
        let (wire, want) = request(self.mission, i);
        let pending = self.client.send_copy(wire).map_err(err("sending"))?;
        let _ = self.gatherer.notify();
        let w = wait_for(
            self.mode,
            "hgmp",
            || {
                Ok(pending
                    .receive()
                    .map_err(err("receiving"))?
                    .map(|r| *r.payload()))
            },
            || {
                let _ = services::block(&self.listener, Duration::from_millis(100));
            },
        )?;
        check_reply(self.mission, i, &w, want)
    }

    fn stop(&mut self) {
        let mut w = RequestWire {
            request: STOP,
            ..Default::default()
        };
        w.header.mission = self.mission;
        let _ = self.client.send_copy(w);
        let _ = self.gatherer.notify();
        self.kid.finish(Duration::from_secs(5));
    }
}

/// Raw iceoryx2 ping-pong.
struct Raw {
    mode: Mode,
    client: Client<S, u64, (), u64, ()>,
    gatherer: Notifier<S>,
    listener: Listener<S>,
    kid: Kid,
}

impl Pinger for Raw {
    fn once(&mut self, i: u32) -> R<()> {
        let v = i as u64;
        let pending = self.client.send_copy(v).map_err(err("sending"))?;
        let _ = self.gatherer.notify();
        let got = wait_for(
            self.mode,
            "raw",
            || {
                Ok(pending
                    .receive()
                    .map_err(err("receiving"))?
                    .map(|r| *r.payload()))
            },
            || {
                let _ = self.listener.timed_wait(|_| {}, Duration::from_millis(100));
            },
        )?;
        if got != v + 1 {
            return Err(format!("raw: reply {got} to {v}"));
        }
        Ok(())
    }

    fn stop(&mut self) {
        let _ = self.client.send_copy(u64::MAX);
        let _ = self.gatherer.notify();
        self.kid.finish(Duration::from_secs(5));
    }
}

/// The same exchange over a Unix domain socket.
struct Sock {
    mission: u64,
    mode: Mode,
    stream: Option<UnixStream>,
    kid: Kid,
}

impl Pinger for Sock {
    fn once(&mut self, i: u32) -> R<()> {
        let s = self.stream.as_mut().ok_or("socket closed")?;
        let (wire, want) = request(self.mission, i);
        write_msg(s, &request_bytes(&wire))?;
        let mut buf = [0u8; RESP_LEN];
        if !read_msg(s, &mut buf, self.mode)? {
            return Err("socket: the gatherer closed the connection".into());
        }
        check_reply(self.mission, i, &response_from(&buf), want)
    }

    fn stop(&mut self) {
        // End of stream tells the child to exit.
        self.stream = None;
        self.kid.finish(Duration::from_secs(5));
    }
}

/// The hunter's ports of one mode's mission (created before the children start).
struct Side {
    env: MissionEnv,
    // Declared last: dropped after every port.
    services: services::Services,
    _raw: Vec<Box<dyn std::any::Any>>,
    node: Node<S>,
}

fn side(env: MissionEnv) -> R<Side> {
    let node = services::node(&env, "hunter-0").map_err(err("node"))?;
    let sizes = Sizes {
        agents: 2,
        hunters: 1,
        gatherers: 1,
    };
    let svcs = services::create(&node, &env, sizes).map_err(err("services"))?;
    let rr = node
        .service_builder(&env.service("raw/rr").map_err(err("name"))?)
        .request_response::<u64, u64>()
        .create()
        .map_err(err("raw/rr"))?;
    let ev_g = node
        .service_builder(&env.service("raw/ev/g").map_err(err("name"))?)
        .event()
        .create()
        .map_err(err("raw/ev/g"))?;
    let ev_h = node
        .service_builder(&env.service("raw/ev/h").map_err(err("name"))?)
        .event()
        .create()
        .map_err(err("raw/ev/h"))?;
    Ok(Side {
        env,
        services: svcs,
        _raw: vec![Box::new(rr), Box::new(ev_g), Box::new(ev_h)],
        node,
    })
}

fn hgmp_pinger(side: &Side, mode: Mode) -> R<Hgmp> {
    let svcs = &side.services;
    let client = svcs.gatherers[0]
        .client_builder()
        .create()
        .map_err(err("client"))?;
    let gatherer = svcs.agent_events[GATHERER_SLOT as usize]
        .notifier_builder()
        .create()
        .map_err(err("notifier"))?;
    let listener = svcs.agent_events[HUNTER_SLOT as usize]
        .listener_builder()
        .create()
        .map_err(err("listener"))?;
    let kid = Kid::spawn(&["hgmp", mode.name(), &side.env.name])?;
    Ok(Hgmp {
        mission: side.env.id,
        mode,
        client,
        gatherer,
        listener,
        kid,
    })
}

fn raw_pinger(side: &Side, mode: Mode) -> R<Raw> {
    let open_ev = |what: &str| {
        side.node
            .service_builder(&side.env.service(what).map_err(err("name"))?)
            .event()
            .open()
            .map_err(err(what))
    };
    let rr = side
        .node
        .service_builder(&side.env.service("raw/rr").map_err(err("name"))?)
        .request_response::<u64, u64>()
        .open()
        .map_err(err("raw/rr"))?;
    let client = rr.client_builder().create().map_err(err("client"))?;
    let gatherer = open_ev("raw/ev/g")?
        .notifier_builder()
        .create()
        .map_err(err("notifier"))?;
    let listener = open_ev("raw/ev/h")?
        .listener_builder()
        .create()
        .map_err(err("listener"))?;
    let kid = Kid::spawn(&["raw", mode.name(), &side.env.name])?;
    Ok(Raw {
        mode,
        client,
        gatherer,
        listener,
        kid,
    })
}

fn sock_pinger(side: &Side, mode: Mode) -> R<Sock> {
    std::fs::create_dir_all(&side.env.dir).map_err(err("runtime directory"))?;
    let path: PathBuf = side.env.dir.join("bench.sock");
    let _ = std::fs::remove_file(&path);
    let listener = UnixListener::bind(&path).map_err(err("binding the socket"))?;
    listener
        .set_nonblocking(true)
        .map_err(err("non-blocking accept"))?;
    let mut kid = Kid::spawn(&["socket", mode.name(), &path.to_string_lossy()])?;
    let end = Instant::now() + Duration::from_secs(10);
    let stream = loop {
        match listener.accept() {
            Ok((s, _)) => break s,
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                if Instant::now() > end || !kid.alive() {
                    return Err("the socket child did not connect".into());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            Err(e) => return Err(format!("accept: {e}")),
        }
    };
    stream
        .set_nonblocking(mode == Mode::Spin)
        .map_err(err("socket mode"))?;
    let _ = std::fs::remove_file(&path);
    Ok(Sock {
        mission: side.env.id,
        mode,
        stream: Some(stream),
        kid,
    })
}

// ---- measurement -----------------------------------------------------------------------------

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
            pinger: Box::new(hgmp_pinger(side, mode)?),
        });
        cases.push(Case {
            stats: stats("b raw iceoryx2"),
            pinger: Box::new(raw_pinger(side, mode)?),
        });
        cases.push(Case {
            stats: stats("c unix socket"),
            pinger: Box::new(sock_pinger(side, mode)?),
        });
    }
    let mut i: u32 = 0;
    for c in cases.iter_mut() {
        for _ in 0..warm {
            c.pinger.once(i)?;
            i = i.wrapping_add(1);
        }
    }
    // Cases 0-2 block, 3-5 spin. Each round runs the blocking three, then the spinning three,
    // each trio in an order rotated by one every round: which case comes first after a switch
    // of mode changes where the scheduler puts the processes (see the top of this file), so
    // every case gets each position equally often (`rounds` is a multiple of 3).
    for r in 0..rounds {
        // Ctrl-C: iceoryx2's handler keeps the signal; stop here and clean up.
        if sides
            .iter()
            .any(|s| services::termination_requested(&s.node))
        {
            return Err("interrupted".into());
        }
        let n = (iters * (r + 1) / rounds - iters * r / rounds) as usize;
        let order = [0, 1, 2].map(|k| (k + r as usize) % 3);
        for idx in order.iter().copied().chain(order.iter().map(|k| k + 3)) {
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
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(p) = args.iter().position(|a| a == "child") {
        if let Err(e) = child(&args[p + 1..]) {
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
    GATHERER_CPU.set(cpu).expect("set once");
    // Before pinning: afterwards this process sees one CPU.
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    if cpu.is_some()
        && let Err(e) = pin_self()
    {
        eprintln!("roundtrip: {e}");
        std::process::exit(1);
    }
    let (iters, warm, rounds) = if quick {
        (2_000, 200, 12)
    } else {
        (20_000, 1_000, 12)
    };
    let base = env::unique_name();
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
