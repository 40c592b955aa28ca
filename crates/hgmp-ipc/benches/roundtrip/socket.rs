//! Case c, the same exchange (same message sizes, same checks and conversions: the agent's
//! `answer_request` and `read_response`) over a Unix domain stream socket, blocking
//! `read`/`write`; in spin mode the socket is non-blocking and a read that finds nothing after
//! the spin falls back to a blocking read. The byte format: the wire types' fields,
//! little-endian.

use crate::Side;
use crate::common::{GATHERER_SLOT, HUNTER_SLOT, Mode, R, SPIN, decide, err, expect, offer};
use crate::kids::{Kid, Pinger};
use hgmp_ipc::agent;
use hgmp_ipc::timings::Timings;
use hgmp_proto::Header;
use hgmp_proto::convert;
use hgmp_proto::gatherer_to_hunter::ResponseWire;
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const REQ_LEN: usize = 56;
const RESP_LEN: usize = 48;

/// The gatherer's side: the agent's check and answer, the benchmark's decision.
fn answer(mission: u64, w: &RequestWire) -> ResponseWire {
    let ok = hgmp_shm::fits(&w.header, mission, hunter_to_gatherer::kind::REQUEST, None)
        && w.header.sender == w.hunter;
    let decided = |_, r| Ok(Some(decide(&r)));
    agent::answer_request(mission, GATHERER_SLOT, w, ok, decided, &Timings::default()).0
}

fn header_bytes(h: &Header, b: &mut [u8]) {
    b[0..8].copy_from_slice(&h.mission.to_le_bytes());
    b[8..12].copy_from_slice(&h.tick.to_le_bytes());
    b[12..16].copy_from_slice(&h.sender.to_le_bytes());
    b[16..18].copy_from_slice(&h.version.to_le_bytes());
    b[18..20].copy_from_slice(&h.kind.to_le_bytes());
    b[20..24].copy_from_slice(&h._reserved.to_le_bytes());
    b[24..32].copy_from_slice(&h.sent_ns.to_le_bytes());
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
        sent_ns: u64_at(b, 24),
    }
}

fn request_bytes(w: &RequestWire) -> [u8; REQ_LEN] {
    let mut b = [0u8; REQ_LEN];
    header_bytes(&w.header, &mut b);
    b[32..36].copy_from_slice(&w.request.to_le_bytes());
    b[36..40].copy_from_slice(&w.hunter.to_le_bytes());
    b[40..44].copy_from_slice(&w.task.to_le_bytes());
    b[44..48].copy_from_slice(&w.index.to_le_bytes());
    b[48..56].copy_from_slice(&w.share_gatherer.to_le_bytes());
    b
}

fn request_from(b: &[u8; REQ_LEN]) -> RequestWire {
    RequestWire {
        header: header_from(b),
        request: u32_at(b, 32),
        hunter: u32_at(b, 36),
        task: u32_at(b, 40),
        index: u32_at(b, 44),
        share_gatherer: f64::from_bits(u64_at(b, 48)),
    }
}

fn response_bytes(w: &ResponseWire) -> [u8; RESP_LEN] {
    let mut b = [0u8; RESP_LEN];
    header_bytes(&w.header, &mut b);
    b[32..36].copy_from_slice(&w.response.to_le_bytes());
    b[36..40].copy_from_slice(&w.hunter.to_le_bytes());
    b[40..48].copy_from_slice(&w.bid.to_le_bytes());
    b
}

fn response_from(b: &[u8; RESP_LEN]) -> ResponseWire {
    ResponseWire {
        header: header_from(b),
        response: u32_at(b, 32),
        hunter: u32_at(b, 36),
        bid: f64::from_bits(u64_at(b, 40)),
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

/// The socket gatherer: read a request, answer it; exit at end of stream.
pub fn child(path: &Path, mode: Mode) -> R<()> {
    let mut s = UnixStream::connect(path).map_err(err("connecting"))?;
    if mode == Mode::Spin {
        s.set_nonblocking(true).map_err(err("non-blocking"))?;
    }
    let mut buf = [0u8; REQ_LEN];
    while read_msg(&mut s, &mut buf, mode)? {
        let w = request_from(&buf);
        let wire = answer(w.header.mission, &w);
        write_msg(&mut s, &response_bytes(&wire))?;
    }
    Ok(())
}

/// The same exchange over a Unix domain socket.
pub struct Sock {
    mission: u64,
    mode: Mode,
    stream: Option<UnixStream>,
    kid: Kid,
}

impl Pinger for Sock {
    fn once(&mut self, i: u32) -> R<()> {
        let s = self.stream.as_mut().ok_or("socket closed")?;
        let (req, want) = offer(i);
        let h = Header::new(
            self.mission,
            i,
            HUNTER_SLOT,
            hunter_to_gatherer::kind::REQUEST,
        );
        let wire = convert::request_to_wire(h, HUNTER_SLOT, &req);
        write_msg(s, &request_bytes(&wire))?;
        let mut buf = [0u8; RESP_LEN];
        if !read_msg(s, &mut buf, self.mode)? {
            return Err("socket: the gatherer closed the connection".into());
        }
        let got = agent::read_response(&response_from(&buf), &h, HUNTER_SLOT);
        expect(i, got, want)
    }

    fn stop(&mut self) {
        // End of stream tells the child to exit.
        self.stream = None;
        self.kid.finish(Duration::from_secs(5));
    }
}

pub fn pinger(side: &Side, mode: Mode) -> R<Sock> {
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
