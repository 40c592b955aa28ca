//! Wire messages from other processes through `hgmp_proto::convert`. A hostile or broken
//! process can put any bytes in shared memory, so every field of the `#[repr(C)]` message is
//! taken from the fuzz input (field by field, no transmute: the workspace forbids unsafe code),
//! then the header check and the conversion run on it.
//!
//! Refused message: the error names a field of the message in backticks, reports that field's
//! actual value, and that value must be wrong on its own (a field of 0 or 1 that is 1 is not "an
//! invalid value"). Accepted message: encoding the decoded model message and decoding it again
//! gives the same model message. The header check must pass when the expectation is the header's
//! own mission, kind and tick.

use hgmp_model::messages::{AgentId, Role};
use hgmp_proto::agent_to_world::ToWorld;
use hgmp_proto::convert::{self, Board, Expect, ProtoError};
use hgmp_proto::gatherer_to_hunter::{ReadinessWire, ResponseWire};
use hgmp_proto::hunter_to_gatherer::RequestWire;
use hgmp_proto::world_to_agent::{BoardItem, ObservationWire};
use hgmp_proto::{Header, MAX_GATHERED, MAX_GATHERERS, MAX_STEPS, NONE, PROTOCOL_VERSION};

/// The fuzz input as a stream of little-endian fields; zeros once it runs out.
pub struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data }
    }

    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        let n = N.min(self.data.len());
        out[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        out
    }

    pub fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    pub fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    /// Any bit pattern: NaNs, infinities, subnormals, -0.
    pub fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
}

/// A field's value as the check sees it.
#[derive(Clone, Copy, Debug)]
pub enum V {
    U(u64),
    F(f64),
}

/// The messages a process receives from others, and the index of each in the first byte.
pub const MESSAGES: &[&str] = &[
    "Observation (world -> agent)",
    "BoardItem (world -> agent)",
    "ToWorld announce (agent -> world)",
    "ToWorld report (hunter -> world)",
    "ToWorld step (agent -> world)",
    "Readiness (gatherer -> hunter)",
    "Request (hunter -> gatherer)",
    "Response (gatherer -> hunter)",
    "ToWorld join (agent -> world)",
];

/// Target `proto_decode`: the first byte picks the message, the rest fills its fields.
pub fn proto_decode(data: &[u8]) {
    let mut b = Bytes::new(data);
    let which = b.u8() as usize % MESSAGES.len();
    let header = header(&mut b);
    check_header(&header, &mut b);
    match which {
        0 => observation(header, &mut b),
        1 => board_item(header, &mut b),
        2 => announce(header, &mut b),
        3 => report(header, &mut b),
        4 => step(header, &mut b),
        5 => readiness(header, &mut b),
        6 => request(header, &mut b),
        7 => response(header, &mut b),
        _ => join(header, &mut b),
    }
}

fn header(b: &mut Bytes<'_>) -> Header {
    Header {
        mission: b.u64(),
        tick: b.u32(),
        sender: b.u32(),
        version: b.u16(),
        kind: b.u16(),
        _reserved: b.u32(),
        sent_ns: b.u64(),
    }
}

/// The header check against an expectation that is the header's own (control bit 0) or taken
/// from the input.
fn check_header(h: &Header, b: &mut Bytes<'_>) {
    let control = b.u8();
    let own = control & 1 == 1;
    let expect = if own {
        Expect {
            mission: h.mission,
            kind: h.kind,
            tick: (control & 2 == 2).then_some(h.tick),
        }
    } else {
        Expect {
            mission: b.u64(),
            kind: b.u16(),
            tick: (control & 2 == 2).then(|| b.u32()),
        }
    };
    match convert::check(h, expect) {
        Ok(()) => {
            assert_eq!(h.version, PROTOCOL_VERSION, "accepted {h:?}");
            assert_eq!((h.mission, h.kind), (expect.mission, expect.kind));
            assert!(expect.tick.is_none_or(|t| t == h.tick), "accepted {h:?}");
        }
        Err(e) => {
            let msg = e.to_string();
            let (word, right) = match e {
                ProtoError::Mission { got, want } => ("mission", got == h.mission && got != want),
                ProtoError::Version { got } => {
                    ("version", got == h.version && got != PROTOCOL_VERSION)
                }
                ProtoError::Kind { got, want } => ("kind", got == h.kind && got != want),
                ProtoError::Tick { got, want } => ("tick", got == h.tick && got != want),
                ref other => panic!("the header check gave {other:?}"),
            };
            assert!(msg.contains(word), "`{msg}` does not name the {word}");
            assert!(right, "`{msg}` does not fit {h:?} and {expect:?}");
            if own {
                assert_ne!(h.version, PROTOCOL_VERSION, "refused its own header: {msg}");
            }
        }
    }
}

/// What the receiver knows beyond the message: how many agent slots there are (board items),
/// and which agent sent it (world-bound messages).
#[derive(Clone, Copy, Default)]
struct Ctx {
    agents: u32,
    from: Option<AgentId>,
}

/// A refused message: the error names a field of `fields`, with its value, which is wrong.
fn check_refused(e: &ProtoError, fields: &[(&'static str, V)], ctx: Ctx) {
    let msg = e.to_string();
    let fail = |why: &str| -> ! { panic!("{why}\n  message: {msg}\n  error: {e:?}") };
    let find = |name: &str| {
        fields
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| fail("names a field the message does not have"))
    };
    let (field, actual) = match *e {
        ProtoError::Field { field, value } => {
            let actual = find(field);
            if !matches!(actual, V::U(v) if v == value) {
                fail("reports a value the integer field does not have");
            }
            (field, actual)
        }
        ProtoError::Share { field, value } | ProtoError::Number { field, value, .. } => {
            let actual = find(field);
            if !matches!(actual, V::F(x) if x.to_bits() == value.to_bits()) {
                fail("reports a value the float field does not have");
            }
            (field, actual)
        }
        ProtoError::Pair {
            field,
            value,
            other,
            other_value,
        } => {
            if !matches!(find(field), V::U(v) if v == u64::from(value))
                || !matches!(find(other), V::U(v) if v == u64::from(other_value))
            {
                fail("reports values the pair of fields does not have");
            }
            if (value == NONE) == (other_value == NONE) {
                fail("a pair of fields that is both NONE or neither");
            }
            if !msg.contains(&format!("`{other}`")) {
                fail("does not name the other field of the pair");
            }
            (field, u(value))
        }
        ProtoError::NotHunter { field, from } => {
            if ctx.from != Some(from) || from.role == Role::Hunter {
                fail("blames an agent that did not send the message, or a hunter");
            }
            if !matches!(find(field), V::U(1)) {
                fail("a field that is not set");
            }
            if !msg.contains(&from.to_string()) {
                fail("does not name the agent");
            }
            (field, u(1))
        }
        _ => fail("a conversion error of an unexpected kind"),
    };
    if !msg.contains(&format!("`{field}`")) {
        fail("does not name the field in backticks");
    }
    let alone_is_fine = matches!(e, ProtoError::Pair { .. } | ProtoError::NotHunter { .. });
    if !alone_is_fine && !invalid_alone(field, actual, ctx.agents) {
        fail("calls a valid value of the field invalid");
    }
}

/// Whether `v` is wrong for `field` whatever the other fields hold.
fn invalid_alone(field: &str, v: V, agents: u32) -> bool {
    let u = |v: V| match v {
        V::U(u) => u,
        V::F(_) => panic!("`{field}` is a float"),
    };
    let f = |v: V| match v {
        V::F(x) => x,
        V::U(_) => panic!("`{field}` is an integer"),
    };
    match field {
        "gathered_len" => u(v) > MAX_GATHERED as u64,
        "steps_len" => u(v) > MAX_STEPS as u64,
        "odometer" | "since_gather" => !f(v).is_finite(),
        "cost" | "ann_cost" => !(f(v).is_finite() && f(v) >= 0.0),
        "agr_share_hunter" | "agr_share_gatherer" | "share_gatherer" | "bid" => {
            !(f(v).is_finite() && (0.0..=1.0).contains(&f(v)))
        }
        "agent" => u(v) >= u64::from(agents),
        "item" | "drop_reason" | "rep_kind" | "agr_kind" => !(1..=2).contains(&u(v)),
        "has_announcement" | "has_drop" | "has_agreement" => u(v) > 1,
        "rep_offers_sent" | "rep_offers_rejected" | "index" => u(v) > 255,
        "request" => !(1..=4).contains(&u(v)),
        "response" => !(1..=5).contains(&u(v)),
        "role" => !(1..=3).contains(&u(v)),
        // Both must be NONE or neither: no value of one alone is wrong.
        _ => false,
    }
}

fn u(v: u32) -> V {
    V::U(u64::from(v))
}

fn array<const N: usize>(b: &mut Bytes<'_>) -> [u32; N] {
    std::array::from_fn(|_| b.u32())
}

fn observation(header: Header, b: &mut Bytes<'_>) {
    let w = ObservationWire {
        header,
        agent: b.u32(),
        tile: b.u32(),
        odometer: b.f64(),
        since_gather: b.f64(),
        offered_task: b.u32(),
        offered_tile: b.u32(),
        gathered_len: b.u32() % 16,
        gathered: array(b),
        status: b.u32(),
        _reserved: 0,
        node: [u64::from(b.u32()), u64::from(b.u32())],
    };
    // The same bytes as an entry of a rejoining gatherer's recovered tasks.
    if let Ok(r) = convert::recovered_from_wire(&w) {
        assert!((0.0..=1.0).contains(&r.share), "share {} accepted", r.share);
        assert!(r.agreed_odometer.is_finite() && r.agreed_odometer >= 0.0);
        let again = convert::recovered_to_wire(header, w.agent, &r);
        assert_eq!(convert::recovered_from_wire(&again), Ok(r));
    }
    let fields = [
        ("agent", u(w.agent)),
        ("tile", u(w.tile)),
        ("odometer", V::F(w.odometer)),
        ("since_gather", V::F(w.since_gather)),
        ("offered_task", u(w.offered_task)),
        ("offered_tile", u(w.offered_tile)),
        ("gathered_len", u(w.gathered_len)),
    ];
    match convert::observation_from_wire(&w) {
        Ok(o) => {
            assert_eq!(o.gathered.len(), w.gathered_len as usize);
            assert!(o.odometer.is_finite() && o.since_gather.is_finite());
            let again = convert::observation_to_wire(header, w.agent, &o);
            assert_eq!(convert::observation_from_wire(&again).as_ref(), Ok(&o));
        }
        Err(e) => check_refused(&e, &fields, Ctx::default()),
    }
}

fn board_item(header: Header, b: &mut Bytes<'_>) {
    let agents = u32::from(b.u8());
    let w = BoardItem {
        header,
        item: b.u32() % 4,
        agent: b.u32(),
        task: b.u32(),
        tile: b.u32(),
        extra: b.u32(),
        _reserved: b.u32(),
        cost: b.f64(),
    };
    let fields = [
        ("item", u(w.item)),
        ("agent", u(w.agent)),
        ("task", u(w.task)),
        ("tile", u(w.tile)),
        ("extra", u(w.extra)),
        ("cost", V::F(w.cost)),
    ];
    let agent_of = |slot: u32| (slot < agents).then(|| AgentId::hunter(slot));
    match convert::item_from_wire(&w, agent_of) {
        Ok(board) => {
            let again = match &board {
                Board::Announcement(a) => convert::announcement_to_item(header, a),
                Board::Share(slot, s) => convert::share_to_item(header, *slot, s),
            };
            assert_eq!(convert::item_from_wire(&again, agent_of), Ok(board));
        }
        Err(e) => check_refused(&e, &fields, Ctx { agents, from: None }),
    }
}

/// The agent a world-bound message comes from (the world knows it from the sender's slot).
fn sender(b: &mut Bytes<'_>) -> AgentId {
    let index = b.u32();
    match b.u8() % 3 {
        0 => AgentId::hunter(index),
        1 => AgentId::gatherer(index),
        _ => AgentId::generalist(index),
    }
}

fn to_world(header: Header, b: &mut Bytes<'_>) -> ToWorld {
    let mut m = ToWorld::new(header);
    m.pid_or_phase = b.u32();
    m.role = b.u32();
    m.index = b.u32();
    m.share_tile = b.u32();
    m.share_target = b.u32();
    m.has_announcement = b.u32() % 4;
    m.ann_task = b.u32();
    m.ann_tile = b.u32();
    m.ann_first_posted = b.u32();
    m.has_drop = b.u32() % 4;
    m.drop_task = b.u32();
    m.drop_reason = b.u32() % 4;
    m.ann_cost = b.f64();
    m.rep_task = b.u32();
    m.rep_kind = b.u32() % 4;
    m.rep_offers_sent = b.u32();
    m.rep_offers_rejected = b.u32();
    m.has_agreement = b.u32() % 4;
    m.agr_gatherer = b.u32();
    m.agr_kind = b.u32() % 4;
    m.readiness_sent = b.u32();
    m.agr_share_hunter = b.f64();
    m.agr_share_gatherer = b.f64();
    // A few words of the participant set from the input, at positions it chooses.
    for _ in 0..b.u8() % 4 {
        let word = b.u8() as usize % (MAX_GATHERERS / 64);
        m.participants[word] = b.u64();
    }
    m.steps_len = b.u32() % 16;
    m.steps = array(b);
    m
}

fn to_world_fields(m: &ToWorld) -> Vec<(&'static str, V)> {
    vec![
        ("pid_or_phase", u(m.pid_or_phase)),
        ("role", u(m.role)),
        ("index", u(m.index)),
        ("share_tile", u(m.share_tile)),
        ("share_target", u(m.share_target)),
        ("has_announcement", u(m.has_announcement)),
        ("ann_task", u(m.ann_task)),
        ("ann_tile", u(m.ann_tile)),
        ("ann_first_posted", u(m.ann_first_posted)),
        ("has_drop", u(m.has_drop)),
        ("drop_task", u(m.drop_task)),
        ("drop_reason", u(m.drop_reason)),
        ("ann_cost", V::F(m.ann_cost)),
        ("rep_task", u(m.rep_task)),
        ("rep_kind", u(m.rep_kind)),
        ("rep_offers_sent", u(m.rep_offers_sent)),
        ("rep_offers_rejected", u(m.rep_offers_rejected)),
        ("has_agreement", u(m.has_agreement)),
        ("agr_gatherer", u(m.agr_gatherer)),
        ("agr_kind", u(m.agr_kind)),
        ("readiness_sent", u(m.readiness_sent)),
        ("agr_share_hunter", V::F(m.agr_share_hunter)),
        ("agr_share_gatherer", V::F(m.agr_share_gatherer)),
        ("steps_len", u(m.steps_len)),
    ]
}

fn announce(header: Header, b: &mut Bytes<'_>) {
    let from = sender(b);
    let m = to_world(header, b);
    match convert::announce_from_wire(&m, from) {
        Ok((share, a, d)) => {
            assert_eq!(share.from, from);
            if a.is_some() || d.is_some() {
                assert_eq!(from.role, Role::Hunter, "a {from} announced or dropped");
            }
            let again = convert::announce_to_wire(header, &share, a.as_ref(), d.as_ref());
            assert_eq!(convert::announce_from_wire(&again, from), Ok((share, a, d)));
        }
        Err(e) => check_refused(
            &e,
            &to_world_fields(&m),
            Ctx {
                agents: 0,
                from: Some(from),
            },
        ),
    }
}

fn report(header: Header, b: &mut Bytes<'_>) {
    let hunter = b.u32();
    let m = to_world(header, b);
    match convert::report_from_wire(&m, hunter) {
        Ok(r) => {
            assert_eq!(r.hunter, hunter);
            assert!(r.participants.iter().all(|&g| (g as usize) < MAX_GATHERERS));
            assert!(r.participants.is_sorted(), "participants out of order");
            let again =
                convert::report_to_wire(header, &r).expect("a decoded report fits the wire");
            assert_eq!(convert::report_from_wire(&again, hunter).as_ref(), Ok(&r));
        }
        Err(e) => check_refused(&e, &to_world_fields(&m), Ctx::default()),
    }
}

fn step(header: Header, b: &mut Bytes<'_>) {
    let m = to_world(header, b);
    match convert::step_from_wire(&m) {
        Ok(s) => {
            assert!(s.tiles.len() <= MAX_STEPS);
            let again = convert::step_to_wire(header, &s).expect("a decoded step fits the wire");
            assert_eq!(convert::step_from_wire(&again).as_ref(), Ok(&s));
        }
        Err(e) => check_refused(&e, &to_world_fields(&m), Ctx::default()),
    }
}

fn join(header: Header, b: &mut Bytes<'_>) {
    let m = to_world(header, b);
    match convert::role_from_wire(m.role) {
        Ok(role) => assert_eq!(convert::role_to_wire(role), m.role),
        Err(e) => check_refused(&e, &to_world_fields(&m), Ctx::default()),
    }
}

fn readiness(header: Header, b: &mut Bytes<'_>) {
    let w = ReadinessWire {
        header,
        gatherer: b.u32(),
        hunter: b.u32(),
        task: b.u32(),
        _reserved: b.u32(),
    };
    let r = convert::readiness_from_wire(&w);
    assert_eq!(
        (r.gatherer, r.hunter, r.task),
        (w.gatherer, w.hunter, w.task)
    );
    assert_eq!(
        convert::readiness_from_wire(&convert::readiness_to_wire(header, &r)),
        r
    );
}

fn request(header: Header, b: &mut Bytes<'_>) {
    let w = RequestWire {
        header,
        request: b.u32() % 8,
        hunter: b.u32(),
        task: b.u32(),
        index: b.u32(),
        share_gatherer: b.f64(),
    };
    let fields = [
        ("request", u(w.request)),
        ("hunter", u(w.hunter)),
        ("task", u(w.task)),
        ("index", u(w.index)),
        ("share_gatherer", V::F(w.share_gatherer)),
    ];
    match convert::request_from_wire(&w) {
        Ok(r) => {
            let again = convert::request_to_wire(header, w.hunter, &r);
            assert_eq!(convert::request_from_wire(&again), Ok(r));
        }
        Err(e) => check_refused(&e, &fields, Ctx::default()),
    }
}

fn response(header: Header, b: &mut Bytes<'_>) {
    let w = ResponseWire {
        header,
        response: b.u32() % 8,
        hunter: b.u32(),
        bid: b.f64(),
    };
    let fields = [
        ("response", u(w.response)),
        ("hunter", u(w.hunter)),
        ("bid", V::F(w.bid)),
    ];
    match convert::response_from_wire(&w) {
        Ok(r) => {
            let again = convert::response_to_wire(header, w.hunter, r.as_ref());
            assert_eq!(convert::response_from_wire(&again), Ok(r));
        }
        Err(e) => check_refused(&e, &fields, Ctx::default()),
    }
}
