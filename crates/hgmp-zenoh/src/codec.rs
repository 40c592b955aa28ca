//! The bytes of HGMP's wire types on Zenoh. iceoryx2 moves the `#[repr(C)]` structs of
//! `hgmp-proto` through shared memory as they are; between hosts each one is written field by
//! field, little-endian, in declaration order (f64 as its bits), with no padding, so that the
//! two ends need not agree on a layout and a receiver can refuse any byte string that is not
//! exactly one message long. Decoding never panics: a wrong length or tag is a [`CodecError`].
//!
//! A [`Frame`] is what the bridges' ordered streams carry: a tag byte, then one message (or a
//! count and that many items, for the slices of phase 1 and 3, and a gatherer's messages to the
//! other gatherers).

use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::gatherer_to_gatherer::PeerWire;
use hgmp_proto::gatherer_to_hunter::{ReadinessWire, ResponseWire};
use hgmp_proto::header::Header;
use hgmp_proto::hunter_to_gatherer::RequestWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire, Phase};

/// The version of the bridges' frames: the tags of [`Frame`] and the fields, their order and
/// kinds, of every message this file writes. Bump it with any change of either (a new tag, a
/// field added, moved or resized), as `hgmp_proto::PROTOCOL_VERSION` is bumped for the
/// messages' meaning: bridges of two builds compare both in the mission reply's handshake
/// (`handshake.rs`) and refuse each other when they differ.
pub const FRAME_VERSION: u16 = 1;

/// Most items of one slice frame (observations and board items): far above any mission the
/// limits allow on one host, and a bound on what a hostile peer can make a bridge allocate.
pub const MAX_ITEMS: usize = 1 << 16;

/// Why bytes from the network are not a message.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum CodecError {
    #[error("a message of {got} bytes where {want} were expected")]
    Length { want: usize, got: usize },
    #[error("unknown frame tag {0}")]
    Tag(u8),
    #[error("an empty frame")]
    Empty,
    #[error("a slice of {0} items (at most {MAX_ITEMS})")]
    TooMany(usize),
}

/// Writes fields little-endian.
#[derive(Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
}

/// Reads fields little-endian from a slice whose length was checked first.
pub struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // Callers check the length before reading (`Wire::SIZE`); a short slice reads zeros
        // rather than panic.
        let n = N.min(self.0.len());
        out[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        out
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
}

/// A fixed-size message with a byte form.
pub trait Wire: Sized {
    /// Bytes of one message.
    const SIZE: usize;
    fn write(&self, w: &mut Writer);
    fn read(r: &mut Reader<'_>) -> Self;

    fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(Vec::with_capacity(Self::SIZE));
        self.write(&mut w);
        w.0
    }

    /// Exactly one message.
    fn from_bytes(b: &[u8]) -> Result<Self, CodecError> {
        if b.len() != Self::SIZE {
            return Err(CodecError::Length {
                want: Self::SIZE,
                got: b.len(),
            });
        }
        Ok(Self::read(&mut Reader(b)))
    }
}

/// `impl Wire` from the list of fields: `name: kind` with kind one of u16, u32, u64, f64,
/// `[u32; N]`/`[u64; N]` (as `u32s`/`u64s`), or a nested `header`.
macro_rules! wire {
    ($ty:ty, $init:expr, { $($f:ident : $k:ident),* $(,)? }) => {
        impl Wire for $ty {
            const SIZE: usize = 0 $(+ wire!(@size $k, $f, $init))*;
            fn write(&self, w: &mut Writer) {
                $( wire!(@w $k, w, self.$f); )*
            }
            fn read(r: &mut Reader<'_>) -> Self {
                #[allow(clippy::redundant_closure_call)]
                let mut m: $ty = ($init)();
                $( wire!(@r $k, r, m.$f); )*
                m
            }
        }
    };
    (@size u16, $f:ident, $init:expr) => { 2 };
    (@size u32, $f:ident, $init:expr) => { 4 };
    (@size u64, $f:ident, $init:expr) => { 8 };
    (@size f64, $f:ident, $init:expr) => { 8 };
    (@size header, $f:ident, $init:expr) => { <Header as Wire>::SIZE };
    (@size u32s, $f:ident, $init:expr) => { 4 * wire!(@len $f) };
    (@size u64s, $f:ident, $init:expr) => { 8 * wire!(@len $f) };
    (@len steps) => { hgmp_proto::MAX_STEPS };
    (@len gathered) => { hgmp_proto::MAX_GATHERED };
    (@len participants) => { hgmp_proto::MAX_GATHERERS / 64 };
    (@len node) => { 2 };
    (@len comms) => { hgmp_model::comms::TALLY_WORDS };
    (@len silent_gatherer) => { hgmp_proto::MAX_SILENT };
    (@len silent_answered) => { hgmp_proto::MAX_SILENT };
    (@w header, $w:ident, $v:expr) => { $v.write($w) };
    (@w u32s, $w:ident, $v:expr) => { for x in $v.iter() { $w.u32(*x) } };
    (@w u64s, $w:ident, $v:expr) => { for x in $v.iter() { $w.u64(*x) } };
    (@w $k:ident, $w:ident, $v:expr) => { $w.$k($v) };
    (@r header, $r:ident, $v:expr) => { $v = Header::read($r) };
    (@r u32s, $r:ident, $v:expr) => { for x in $v.iter_mut() { *x = $r.u32() } };
    (@r u64s, $r:ident, $v:expr) => { for x in $v.iter_mut() { *x = $r.u64() } };
    (@r $k:ident, $r:ident, $v:expr) => { $v = $r.$k() };
}

// `sent_ns` stays behind: another host's monotonic clock means nothing here (0: not timed).
wire!(Header, Header::default, {
    mission: u64, tick: u32, sender: u32, version: u16, kind: u16, _reserved: u32,
});
wire!(Phase, Phase::default, { header: header, phase: u32, items: u32 });
wire!(ObservationWire, ObservationWire::default, {
    header: header, agent: u32, tile: u32, odometer: f64, since_gather: f64,
    offered_task: u32, offered_tile: u32, gathered_len: u32, gathered: u32s,
    status: u32, _reserved: u32, node: u64s,
});
wire!(BoardItem, BoardItem::default, {
    header: header, item: u32, agent: u32, task: u32, tile: u32, extra: u32,
    _reserved: u32, cost: f64,
});
wire!(ToWorld, || ToWorld::new(Header::default()), {
    header: header, pid_or_phase: u32, role: u32, index: u32,
    share_tile: u32, share_target: u32, has_announcement: u32, ann_task: u32, ann_tile: u32,
    ann_first_posted: u32, has_drop: u32, drop_task: u32, drop_reason: u32, ann_cost: f64,
    rep_task: u32, rep_kind: u32, rep_offers_sent: u32, rep_offers_rejected: u32,
    has_agreement: u32, agr_gatherer: u32, agr_kind: u32, readiness_sent: u32,
    agr_share_hunter: f64, agr_share_gatherer: f64, participants: u64s,
    steps_len: u32, steps: u32s, refused: u32, unanswered: u32,
    has_claim: u32, claim_hunter: u32, claim_task: u32, comms: u32s, claim_share: f64,
    silent_len: u32, silent_gatherer: u32s, silent_answered: u32s,
});
wire!(ReadinessWire, ReadinessWire::default, {
    header: header, gatherer: u32, hunter: u32, task: u32, _reserved: u32,
});
wire!(RequestWire, RequestWire::default, {
    header: header, request: u32, hunter: u32, task: u32, index: u32, share_gatherer: f64,
});
wire!(ResponseWire, ResponseWire::default, {
    header: header, response: u32, hunter: u32, bid: f64,
});
wire!(PeerWire, PeerWire::default, {
    header: header, from: u32, to: u32, message: u32, entries: u32, task: u32, agent: u32,
    tick: u32, _reserved: u32, value: f64,
});

/// One message of a bridge's ordered stream.
#[derive(Clone, Debug, PartialEq)]
pub enum Frame {
    /// World host -> remote hosts: a phase signal.
    Phase(Phase),
    /// World host -> remote hosts: phase 1's observations (one sample).
    Obs(Vec<ObservationWire>),
    /// World host -> remote hosts: phase 3's board (one sample).
    Board(Vec<BoardItem>),
    /// Either way: a gatherer's readiness for a hunter on another host.
    Ready(ReadinessWire),
    /// Remote host -> world host: what an agent tells the world.
    Up(Box<ToWorld>),
    /// Either way: a gatherer's slice of messages to the other gatherers (phase 3), for the
    /// gatherers on other hosts.
    Peer(Vec<PeerWire>),
}

impl Frame {
    /// The slot a frame of an agent speaks for (`Up`, `Ready`); none for the world's frames.
    pub fn sender(&self) -> Option<usize> {
        match self {
            Frame::Up(m) => Some(m.header.sender as usize),
            Frame::Ready(w) => Some(w.header.sender as usize),
            // An empty slice speaks for nobody (an honest gatherer never sends one).
            Frame::Peer(v) => v.first().map(|w| w.header.sender as usize),
            Frame::Phase(_) | Frame::Obs(_) | Frame::Board(_) => None,
        }
    }
}

mod tag {
    pub const PHASE: u8 = 1;
    pub const OBS: u8 = 2;
    pub const BOARD: u8 = 3;
    pub const READY: u8 = 4;
    pub const UP: u8 = 5;
    pub const PEER: u8 = 6;
}

fn slice_to_bytes<T: Wire>(t: u8, items: &[T]) -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(5 + items.len() * T::SIZE));
    w.0.push(t);
    w.u32(items.len() as u32);
    for i in items {
        i.write(&mut w);
    }
    w.0
}

fn slice_from_bytes<T: Wire>(b: &[u8]) -> Result<Vec<T>, CodecError> {
    let Some((count, rest)) = b.split_first_chunk::<4>() else {
        return Err(CodecError::Length {
            want: 4,
            got: b.len(),
        });
    };
    let n = u32::from_le_bytes(*count) as usize;
    if n > MAX_ITEMS {
        return Err(CodecError::TooMany(n));
    }
    if rest.len() != n * T::SIZE {
        return Err(CodecError::Length {
            want: n * T::SIZE,
            got: rest.len(),
        });
    }
    Ok(rest
        .chunks_exact(T::SIZE)
        .map(|c| T::read(&mut Reader(c)))
        .collect())
}

fn one_to_bytes<T: Wire>(t: u8, m: &T) -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(1 + T::SIZE));
    w.0.push(t);
    m.write(&mut w);
    w.0
}

impl Frame {
    pub fn to_bytes(&self) -> Vec<u8> {
        match self {
            Frame::Phase(m) => one_to_bytes(tag::PHASE, m),
            Frame::Obs(v) => slice_to_bytes(tag::OBS, v),
            Frame::Board(v) => slice_to_bytes(tag::BOARD, v),
            Frame::Ready(m) => one_to_bytes(tag::READY, m),
            Frame::Up(m) => one_to_bytes(tag::UP, m.as_ref()),
            Frame::Peer(v) => slice_to_bytes(tag::PEER, v),
        }
    }

    pub fn from_bytes(b: &[u8]) -> Result<Frame, CodecError> {
        let (&t, rest) = b.split_first().ok_or(CodecError::Empty)?;
        Ok(match t {
            tag::PHASE => Frame::Phase(Phase::from_bytes(rest)?),
            tag::OBS => Frame::Obs(slice_from_bytes(rest)?),
            tag::BOARD => Frame::Board(slice_from_bytes(rest)?),
            tag::READY => Frame::Ready(ReadinessWire::from_bytes(rest)?),
            tag::UP => Frame::Up(Box::new(ToWorld::from_bytes(rest)?)),
            tag::PEER => Frame::Peer(slice_from_bytes(rest)?),
            other => return Err(CodecError::Tag(other)),
        })
    }
}

/// The protocol version in the header of a frame's (first) message, read without decoding the
/// rest: what a frame of another build says it is, though its length or tag may not fit this
/// build's. None for an unknown tag, or bytes too short to hold a header.
pub fn header_version(b: &[u8]) -> Option<u16> {
    // The header's version follows its mission (u64), tick and sender (u32 each).
    const AT: usize = 8 + 4 + 4;
    let (&t, rest) = b.split_first()?;
    let header = match t {
        tag::PHASE | tag::READY | tag::UP => rest,
        tag::OBS | tag::BOARD | tag::PEER => rest.get(4..)?,
        _ => return None,
    };
    let v = header.get(AT..AT + 2)?;
    Some(u16::from_le_bytes([v[0], v[1]]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header::new(0x0123_4567_89ab_cdef, 77, 3, 9)
    }

    #[test]
    fn every_frame_comes_back_as_it_went() {
        let mut o = ObservationWire {
            header: header(),
            odometer: 12.5,
            since_gather: f64::from_bits(0x7ff8_0000_0000_0001),
            node: [u64::MAX, 42],
            ..Default::default()
        };
        o.gathered[3] = 9;
        let mut up = ToWorld::new(header());
        up.participants[15] = 1 << 63;
        up.steps[9] = 5;
        up.agr_share_gatherer = 0.25;
        let frames = [
            Frame::Phase(Phase {
                header: header(),
                phase: 4,
                items: 6,
            }),
            Frame::Obs(vec![o, ObservationWire::default()]),
            Frame::Board(vec![BoardItem {
                cost: 3.5,
                extra: 2,
                ..Default::default()
            }]),
            Frame::Board(vec![]),
            Frame::Ready(ReadinessWire {
                header: header(),
                gatherer: 1,
                hunter: 2,
                task: 3,
                _reserved: 0,
            }),
            Frame::Up(Box::new(up)),
            Frame::Peer(vec![
                PeerWire {
                    header: header(),
                    from: 1,
                    to: 2,
                    message: 0,
                    entries: 2,
                    task: 7,
                    agent: 3,
                    tick: 76,
                    _reserved: 0,
                    value: f64::from_bits(0xfff0_0000_0000_0002),
                },
                PeerWire::default(),
            ]),
        ];
        for f in frames {
            let b = f.to_bytes();
            let back = Frame::from_bytes(&b).unwrap();
            // Bit for bit (NaN payloads included).
            assert_eq!(back.to_bytes(), b);
        }
        let r = RequestWire {
            header: header(),
            share_gatherer: 0.75,
            index: 2,
            ..Default::default()
        };
        assert_eq!(RequestWire::from_bytes(&r.to_bytes()).unwrap(), r);
        let s = ResponseWire {
            header: header(),
            bid: -0.0,
            response: 3,
            hunter: 1,
        };
        assert_eq!(
            ResponseWire::from_bytes(&s.to_bytes())
                .unwrap()
                .bid
                .to_bits(),
            (-0.0f64).to_bits()
        );
    }

    #[test]
    fn hostile_bytes_are_errors_not_panics() {
        assert_eq!(Frame::from_bytes(&[]), Err(CodecError::Empty));
        assert_eq!(Frame::from_bytes(&[99, 0]), Err(CodecError::Tag(99)));
        let good = Frame::Phase(Phase::default()).to_bytes();
        for cut in 0..good.len() {
            assert!(Frame::from_bytes(&good[..cut]).is_err(), "cut at {cut}");
        }
        let mut long = good.clone();
        long.push(0);
        assert!(Frame::from_bytes(&long).is_err());
        // A count that promises more items than there are bytes, or far too many.
        let mut b = vec![2u8];
        b.extend_from_slice(&3u32.to_le_bytes());
        assert!(matches!(
            Frame::from_bytes(&b),
            Err(CodecError::Length { .. })
        ));
        let mut b = vec![3u8];
        b.extend_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(
            Frame::from_bytes(&b),
            Err(CodecError::TooMany(u32::MAX as usize))
        );
        // A gatherer's peer messages: cut, padded, or a count beyond any slice.
        let peers = Frame::Peer(vec![PeerWire::default(); 2]).to_bytes();
        for cut in 1..peers.len() {
            assert!(
                Frame::from_bytes(&peers[..cut]).is_err(),
                "peer cut at {cut}"
            );
        }
        let mut padded = peers.clone();
        padded.extend_from_slice(&[0; 64]);
        assert!(matches!(
            Frame::from_bytes(&padded),
            Err(CodecError::Length { .. })
        ));
        let mut b = vec![6u8];
        b.extend_from_slice(&(MAX_ITEMS as u32 + 1).to_le_bytes());
        assert_eq!(
            Frame::from_bytes(&b),
            Err(CodecError::TooMany(MAX_ITEMS + 1))
        );
        // Every prefix of every length of random-ish bytes: no panic.
        let noise: Vec<u8> = (0..600u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect();
        for t in 0..8u8 {
            for n in 0..noise.len() {
                let mut b = vec![t];
                b.extend_from_slice(&noise[..n]);
                let _ = Frame::from_bytes(&b);
            }
        }
    }

    #[test]
    fn a_frames_header_version_is_read_without_decoding_it() {
        let mut h = header();
        h.version = 5;
        let up = Frame::Up(Box::new(ToWorld::new(h))).to_bytes();
        assert_eq!(header_version(&up), Some(5));
        // Cut: the rest does not decode, the header still says what it is.
        assert!(Frame::from_bytes(&up[..40]).is_err());
        assert_eq!(header_version(&up[..40]), Some(5));
        let peers = Frame::Peer(vec![PeerWire {
            header: h,
            ..Default::default()
        }])
        .to_bytes();
        assert_eq!(header_version(&peers), Some(5));
        let ours = Frame::Phase(Phase {
            header: header(),
            phase: 1,
            items: 0,
        })
        .to_bytes();
        assert_eq!(header_version(&ours), Some(hgmp_proto::PROTOCOL_VERSION));
        // No header: an empty slice, an unknown tag, too few bytes.
        assert_eq!(header_version(&Frame::Peer(vec![]).to_bytes()), None);
        assert_eq!(header_version(&[99; 64]), None);
        assert_eq!(header_version(&up[..17]), None);
        assert_eq!(header_version(&[]), None);
    }

    /// The frames' layout as this build writes it. A change of it fails here: bump
    /// [`FRAME_VERSION`] with it and write the new figures (bridges of the two builds then
    /// refuse each other at once instead of dropping each other's frames).
    #[test]
    fn the_frame_version_goes_with_the_layout() {
        let sizes = [
            <Header as Wire>::SIZE,
            <Phase as Wire>::SIZE,
            <ObservationWire as Wire>::SIZE,
            <BoardItem as Wire>::SIZE,
            <ToWorld as Wire>::SIZE,
            <ReadinessWire as Wire>::SIZE,
            <RequestWire as Wire>::SIZE,
            <ResponseWire as Wire>::SIZE,
            <PeerWire as Wire>::SIZE,
        ];
        let tags = [
            tag::PHASE,
            tag::OBS,
            tag::BOARD,
            tag::READY,
            tag::UP,
            tag::PEER,
        ];
        assert_eq!(
            (FRAME_VERSION, sizes, tags),
            (
                1,
                [24, 32, 128, 56, 624, 40, 48, 40, 64],
                [1, 2, 3, 4, 5, 6]
            ),
            "the frames changed: bump FRAME_VERSION"
        );
    }

    #[test]
    fn sizes_are_the_sums_of_the_fields() {
        assert_eq!(<Header as Wire>::SIZE, 24);
        assert_eq!(<Phase as Wire>::SIZE, 32);
        assert_eq!(<ReadinessWire as Wire>::SIZE, 40);
        assert_eq!(<PeerWire as Wire>::SIZE, 64);
    }
}
