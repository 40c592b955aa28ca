//! Model messages to wire messages and back. Decoding checks everything a receiver can check
//! without state: header (mission, version, kind, tick), enum tags, lengths, ranges of shares
//! and bids. What fits the receiver's state is for the state machines to judge.

use crate::agent_to_world::{ToWorld, role};
use crate::gatherer_to_hunter::{ReadinessWire, ResponseWire, response};
use crate::header::Header;
use crate::hunter_to_gatherer::{RequestWire, request};
use crate::world_to_agent::{self, BoardItem, ObservationWire, item, status};
use crate::{MAX_GATHERED, MAX_GATHERERS, MAX_STEPS, NONE, PROTOCOL_VERSION};
use hgmp_model::messages::{
    AgentId, Agreement, Announcement, AssignedTask, Drop, DropReason, GathererResponse,
    HunterRequest, MapShare, NegotiationKind, NegotiationReport, Observation, Readiness, Role,
    Sighting, Step,
};
use thiserror::Error;

/// Why a received message was dropped.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ProtoError {
    #[error("message of another mission ({got:#x}, expected {want:#x})")]
    Mission { got: u64, want: u64 },
    #[error("protocol version {got}, expected {}", PROTOCOL_VERSION)]
    Version { got: u16 },
    #[error("message kind {got}, expected {want}")]
    Kind { got: u16, want: u16 },
    #[error("message of tick {got}, expected tick {want}")]
    Tick { got: u32, want: u32 },
    #[error("sender slot {got} is not {want}")]
    Sender { got: u32, want: u32 },
    #[error("field `{field}` has the invalid value {value}")]
    Field { field: &'static str, value: u64 },
    #[error("field `{field}` is {value:?}, not a finite number in [0, 1]")]
    Share { field: &'static str, value: f64 },
    /// A float field outside its range (NaN, infinite, negative cost).
    #[error("field `{field}` is {value:?}, not {expected}")]
    Number {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// Two fields that must both be `NONE` or neither.
    #[error("field `{field}` is {} but `{other}` is {}: both must be NONE or neither", show(*.value), show(*.other_value))]
    Pair {
        field: &'static str,
        value: u32,
        other: &'static str,
        other_value: u32,
    },
    /// A field only a hunter may set, set by another agent.
    #[error("field `{field}` is set by {from}, but only hunters may set it")]
    NotHunter { field: &'static str, from: AgentId },
}

/// A `u32` field's value in messages: `NONE` by name.
fn show(v: u32) -> String {
    if v == NONE {
        "NONE".to_owned()
    } else {
        v.to_string()
    }
}

/// A finite float, or the error naming `field`.
fn finite(field: &'static str, v: f64) -> Result<f64, ProtoError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ProtoError::Number {
            field,
            value: v,
            expected: "a finite number",
        })
    }
}

/// A finite float >= 0 (a cost), or the error naming `field`.
fn cost(field: &'static str, v: f64) -> Result<f64, ProtoError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ProtoError::Number {
            field,
            value: v,
            expected: "a finite number >= 0",
        })
    }
}

/// What a receiver expects of a header.
#[derive(Clone, Copy, Debug)]
pub struct Expect {
    pub mission: u64,
    pub kind: u16,
    /// `None`: any tick.
    pub tick: Option<u32>,
}

/// Check a header against what the receiver expects.
pub fn check(h: &Header, e: Expect) -> Result<(), ProtoError> {
    if h.mission != e.mission {
        return Err(ProtoError::Mission {
            got: h.mission,
            want: e.mission,
        });
    }
    if h.version != PROTOCOL_VERSION {
        return Err(ProtoError::Version { got: h.version });
    }
    if h.kind != e.kind {
        return Err(ProtoError::Kind {
            got: h.kind,
            want: e.kind,
        });
    }
    if let Some(t) = e.tick
        && h.tick != t
    {
        return Err(ProtoError::Tick {
            got: h.tick,
            want: t,
        });
    }
    Ok(())
}

fn share(field: &'static str, v: f64) -> Result<f64, ProtoError> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(ProtoError::Share { field, value: v })
    }
}

fn opt(v: Option<u32>) -> u32 {
    v.unwrap_or(NONE)
}

fn unopt(v: u32) -> Option<u32> {
    (v != NONE).then_some(v)
}

/// The wire number of a role.
pub fn role_to_wire(r: Role) -> u32 {
    match r {
        Role::Hunter => role::HUNTER,
        Role::Gatherer => role::GATHERER,
        Role::Generalist => role::GENERALIST,
    }
}

/// The role of a wire number.
pub fn role_from_wire(r: u32) -> Result<Role, ProtoError> {
    match r {
        role::HUNTER => Ok(Role::Hunter),
        role::GATHERER => Ok(Role::Gatherer),
        role::GENERALIST => Ok(Role::Generalist),
        other => Err(ProtoError::Field {
            field: "role",
            value: other as u64,
        }),
    }
}

// ---- world -> agent

pub fn observation_to_wire(h: Header, agent: u32, o: &Observation) -> ObservationWire {
    let mut gathered = [NONE; MAX_GATHERED];
    let n = o.gathered.len().min(MAX_GATHERED);
    gathered[..n].copy_from_slice(&o.gathered[..n]);
    ObservationWire {
        header: h,
        agent,
        tile: o.tile,
        odometer: o.odometer,
        since_gather: o.since_gather,
        offered_task: o.offered.map_or(NONE, |s| s.task),
        offered_tile: o.offered.map_or(NONE, |s| s.tile),
        gathered_len: n as u32,
        gathered,
        status: status::MEMBER,
        _reserved: 0,
        node: [0; 2],
    }
}

/// A task handed back to the gatherer of `agent` (slot): an extra entry of the observation
/// slice, after the agents' own. The task's share and agreed odometer ride in the odometer
/// fields.
pub fn recovered_to_wire(h: Header, agent: u32, r: &AssignedTask) -> ObservationWire {
    ObservationWire {
        header: Header {
            kind: world_to_agent::kind::RECOVERED,
            ..h
        },
        agent,
        tile: r.tile,
        odometer: r.share,
        since_gather: r.agreed_odometer,
        offered_task: r.task,
        offered_tile: r.tile,
        gathered_len: 0,
        gathered: [NONE; MAX_GATHERED],
        status: status::MEMBER,
        _reserved: 0,
        node: [0; 2],
    }
}

/// Decode an entry of [`recovered_to_wire`].
pub fn recovered_from_wire(w: &ObservationWire) -> Result<AssignedTask, ProtoError> {
    if w.offered_task == NONE || w.tile == NONE {
        return Err(ProtoError::Field {
            field: "offered_task",
            value: w.offered_task as u64,
        });
    }
    if !(w.since_gather.is_finite() && w.since_gather >= 0.0) {
        return Err(ProtoError::Field {
            field: "since_gather",
            value: w.since_gather.to_bits(),
        });
    }
    Ok(AssignedTask {
        task: w.offered_task,
        tile: w.tile,
        share: share("share", w.odometer)?,
        agreed_odometer: w.since_gather,
    })
}

/// An iceoryx2 node id (`UniqueNodeId::value`) as [`ObservationWire::node`].
pub fn node_to_wire(id: u128) -> [u64; 2] {
    [id as u64, (id >> 64) as u64]
}

/// [`ObservationWire::node`] as a node id (0: none).
pub fn node_from_wire(w: [u64; 2]) -> u128 {
    w[0] as u128 | (w[1] as u128) << 64
}

pub fn observation_from_wire(w: &ObservationWire) -> Result<Observation, ProtoError> {
    if w.gathered_len as usize > MAX_GATHERED {
        return Err(ProtoError::Field {
            field: "gathered_len",
            value: w.gathered_len as u64,
        });
    }
    finite("odometer", w.odometer)?;
    finite("since_gather", w.since_gather)?;
    let offered = match (unopt(w.offered_task), unopt(w.offered_tile)) {
        (Some(task), Some(tile)) => Some(Sighting { task, tile }),
        (None, None) => None,
        _ => {
            return Err(ProtoError::Pair {
                field: "offered_task",
                value: w.offered_task,
                other: "offered_tile",
                other_value: w.offered_tile,
            });
        }
    };
    Ok(Observation {
        tick: w.header.tick,
        tile: w.tile,
        odometer: w.odometer,
        since_gather: w.since_gather,
        offered,
        gathered: w.gathered[..w.gathered_len as usize].to_vec(),
        recovered: Vec::new(),
    })
}

pub fn announcement_to_item(h: Header, a: &Announcement) -> BoardItem {
    BoardItem {
        header: h,
        item: item::ANNOUNCEMENT,
        agent: a.hunter,
        task: a.task,
        tile: a.tile,
        extra: a.first_posted,
        _reserved: 0,
        cost: a.cost,
    }
}

/// The share of `slot`, whose agent is `from`.
pub fn share_to_item(h: Header, slot: u32, s: &MapShare) -> BoardItem {
    BoardItem {
        header: h,
        item: item::SHARE,
        agent: slot,
        task: NONE,
        tile: s.tile,
        extra: opt(s.target),
        _reserved: 0,
        cost: 0.0,
    }
}

/// A decoded board item.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Board {
    Announcement(Announcement),
    /// A share and the slot of its sender.
    Share(u32, MapShare),
}

/// Decode a board item; `agent_of` maps a slot to its agent (None: no such slot).
pub fn item_from_wire(
    w: &BoardItem,
    agent_of: impl Fn(u32) -> Option<AgentId>,
) -> Result<Board, ProtoError> {
    match w.item {
        item::ANNOUNCEMENT => {
            cost("cost", w.cost)?;
            Ok(Board::Announcement(Announcement {
                hunter: w.agent,
                task: w.task,
                tile: w.tile,
                cost: w.cost,
                first_posted: w.extra,
            }))
        }
        item::SHARE => {
            let from = agent_of(w.agent).ok_or(ProtoError::Field {
                field: "agent",
                value: w.agent as u64,
            })?;
            Ok(Board::Share(
                w.agent,
                MapShare {
                    from,
                    tile: w.tile,
                    target: unopt(w.extra),
                },
            ))
        }
        other => Err(ProtoError::Field {
            field: "item",
            value: other as u64,
        }),
    }
}

// ---- agent -> world

/// Phase 2: what an agent announces.
pub fn announce_to_wire(
    h: Header,
    share: &MapShare,
    announcement: Option<&Announcement>,
    drop: Option<&Drop>,
) -> ToWorld {
    let mut m = ToWorld::new(h);
    m.role = role_to_wire(share.from.role);
    m.index = share.from.index;
    m.share_tile = share.tile;
    m.share_target = opt(share.target);
    if let Some(a) = announcement {
        m.has_announcement = 1;
        m.ann_task = a.task;
        m.ann_tile = a.tile;
        m.ann_first_posted = a.first_posted;
        m.ann_cost = a.cost;
    }
    if let Some(d) = drop {
        m.has_drop = 1;
        m.drop_task = d.task;
        m.drop_reason = match d.reason {
            DropReason::Unprofitable => 1,
            DropReason::Patience => 2,
        };
    }
    m
}

/// Decoded phase 2 message of the agent `from`.
pub type Announced = (MapShare, Option<Announcement>, Option<Drop>);

pub fn announce_from_wire(m: &ToWorld, from: AgentId) -> Result<Announced, ProtoError> {
    let share = MapShare {
        from,
        tile: m.share_tile,
        target: unopt(m.share_target),
    };
    let hunter_only = |field| {
        if from.role == Role::Hunter {
            Ok(())
        } else {
            Err(ProtoError::NotHunter { field, from })
        }
    };
    let announcement = match m.has_announcement {
        0 => None,
        1 => {
            hunter_only("has_announcement")?;
            Some(Announcement {
                hunter: from.index,
                task: m.ann_task,
                tile: m.ann_tile,
                cost: cost("ann_cost", m.ann_cost)?,
                first_posted: m.ann_first_posted,
            })
        }
        v => {
            return Err(ProtoError::Field {
                field: "has_announcement",
                value: v as u64,
            });
        }
    };
    let drop = match m.has_drop {
        0 => None,
        1 => {
            hunter_only("has_drop")?;
            let reason = match m.drop_reason {
                1 => DropReason::Unprofitable,
                2 => DropReason::Patience,
                v => {
                    return Err(ProtoError::Field {
                        field: "drop_reason",
                        value: v as u64,
                    });
                }
            };
            Some(Drop {
                hunter: from.index,
                task: m.drop_task,
                reason,
            })
        }
        v => {
            return Err(ProtoError::Field {
                field: "has_drop",
                value: v as u64,
            });
        }
    };
    Ok((share, announcement, drop))
}

fn kind_to_wire(k: NegotiationKind) -> u32 {
    match k {
        NegotiationKind::Bargain => 1,
        NegotiationKind::Auction => 2,
    }
}

fn kind_from_wire(field: &'static str, k: u32) -> Result<NegotiationKind, ProtoError> {
    match k {
        1 => Ok(NegotiationKind::Bargain),
        2 => Ok(NegotiationKind::Auction),
        v => Err(ProtoError::Field {
            field,
            value: v as u64,
        }),
    }
}

/// Phase 4: a hunter's report.
pub fn report_to_wire(h: Header, r: &NegotiationReport) -> ToWorld {
    let mut m = ToWorld::new(h);
    m.role = role::HUNTER;
    m.index = r.hunter;
    m.rep_task = r.task;
    m.rep_kind = kind_to_wire(r.kind);
    m.rep_offers_sent = r.offers_sent as u32;
    m.rep_offers_rejected = r.offers_rejected as u32;
    for &g in &r.participants {
        if (g as usize) < MAX_GATHERERS {
            m.participants[g as usize / 64] |= 1 << (g % 64);
        }
    }
    if let Some(a) = &r.agreement {
        m.has_agreement = 1;
        m.agr_gatherer = a.gatherer;
        m.agr_kind = kind_to_wire(a.kind);
        m.agr_share_hunter = a.share_hunter;
        m.agr_share_gatherer = a.share_gatherer;
    }
    m
}

pub fn report_from_wire(m: &ToWorld, hunter: u32) -> Result<NegotiationReport, ProtoError> {
    let kind = kind_from_wire("rep_kind", m.rep_kind)?;
    let mut participants = Vec::new();
    for (w, bits) in m.participants.iter().enumerate() {
        for b in 0..64 {
            if bits & (1 << b) != 0 {
                participants.push((w * 64 + b) as u32);
            }
        }
    }
    let small = |field, v: u32| {
        u8::try_from(v).map_err(|_| ProtoError::Field {
            field,
            value: v as u64,
        })
    };
    let agreement = match m.has_agreement {
        0 => None,
        1 => Some(Agreement {
            hunter,
            gatherer: m.agr_gatherer,
            task: m.rep_task,
            share_hunter: share("agr_share_hunter", m.agr_share_hunter)?,
            share_gatherer: share("agr_share_gatherer", m.agr_share_gatherer)?,
            kind: kind_from_wire("agr_kind", m.agr_kind)?,
        }),
        v => {
            return Err(ProtoError::Field {
                field: "has_agreement",
                value: v as u64,
            });
        }
    };
    Ok(NegotiationReport {
        hunter,
        task: m.rep_task,
        kind,
        participants,
        offers_sent: small("rep_offers_sent", m.rep_offers_sent)?,
        offers_rejected: small("rep_offers_rejected", m.rep_offers_rejected)?,
        agreement,
    })
}

/// Phase 5: a step.
pub fn step_to_wire(h: Header, s: &Step) -> ToWorld {
    let mut m = ToWorld::new(h);
    let n = s.tiles.len().min(MAX_STEPS);
    m.steps_len = n as u32;
    m.steps[..n].copy_from_slice(&s.tiles[..n]);
    m
}

pub fn step_from_wire(m: &ToWorld) -> Result<Step, ProtoError> {
    let n = m.steps_len as usize;
    if n > MAX_STEPS {
        return Err(ProtoError::Field {
            field: "steps_len",
            value: n as u64,
        });
    }
    Ok(Step {
        tiles: m.steps[..n].to_vec(),
    })
}

// ---- gatherer <-> hunter

pub fn readiness_to_wire(h: Header, r: &Readiness) -> ReadinessWire {
    ReadinessWire {
        header: h,
        gatherer: r.gatherer,
        hunter: r.hunter,
        task: r.task,
        _reserved: 0,
    }
}

pub fn readiness_from_wire(w: &ReadinessWire) -> Readiness {
    Readiness {
        gatherer: w.gatherer,
        hunter: w.hunter,
        task: w.task,
    }
}

pub fn request_to_wire(h: Header, hunter: u32, r: &HunterRequest) -> RequestWire {
    let (req, task, index, share) = match *r {
        HunterRequest::Offer {
            task,
            share_gatherer,
            index,
        } => (request::OFFER, task, index as u32, share_gatherer),
        HunterRequest::BidRequest { task } => (request::BID_REQUEST, task, 0, 0.0),
        HunterRequest::Award {
            task,
            share_gatherer,
        } => (request::AWARD, task, 0, share_gatherer),
        HunterRequest::Regret { task } => (request::REGRET, task, 0, 0.0),
    };
    RequestWire {
        header: h,
        request: req,
        hunter,
        task,
        index,
        share_gatherer: share,
    }
}

pub fn request_from_wire(w: &RequestWire) -> Result<HunterRequest, ProtoError> {
    Ok(match w.request {
        request::OFFER => HunterRequest::Offer {
            task: w.task,
            share_gatherer: share("share_gatherer", w.share_gatherer)?,
            index: u8::try_from(w.index).map_err(|_| ProtoError::Field {
                field: "index",
                value: w.index as u64,
            })?,
        },
        request::BID_REQUEST => HunterRequest::BidRequest { task: w.task },
        request::AWARD => HunterRequest::Award {
            task: w.task,
            share_gatherer: share("share_gatherer", w.share_gatherer)?,
        },
        request::REGRET => HunterRequest::Regret { task: w.task },
        v => {
            return Err(ProtoError::Field {
                field: "request",
                value: v as u64,
            });
        }
    })
}

/// A response; `None` (the request did not fit the gatherer's state) goes out as REFUSED.
pub fn response_to_wire(h: Header, hunter: u32, r: Option<&GathererResponse>) -> ResponseWire {
    let (resp, bid) = match r {
        Some(GathererResponse::Accept) => (response::ACCEPT, 0.0),
        Some(GathererResponse::Reject) => (response::REJECT, 0.0),
        Some(GathererResponse::Bid(b)) => (response::BID, *b),
        Some(GathererResponse::Ack) => (response::ACK, 0.0),
        None => (response::REFUSED, 0.0),
    };
    ResponseWire {
        header: h,
        response: resp,
        hunter,
        bid,
    }
}

/// `Ok(None)`: the gatherer refused the request.
pub fn response_from_wire(w: &ResponseWire) -> Result<Option<GathererResponse>, ProtoError> {
    Ok(match w.response {
        response::ACCEPT => Some(GathererResponse::Accept),
        response::REJECT => Some(GathererResponse::Reject),
        response::BID => Some(GathererResponse::Bid(share("bid", w.bid)?)),
        response::ACK => Some(GathererResponse::Ack),
        response::REFUSED => None,
        v => {
            return Err(ProtoError::Field {
                field: "response",
                value: v as u64,
            });
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{agent_to_world, gatherer_to_hunter, hunter_to_gatherer, world_to_agent};

    fn h(kind: u16) -> Header {
        Header::new(42, 7, 3, kind)
    }

    #[test]
    fn observation_round_trip() {
        let o = Observation {
            tick: 7,
            tile: 12,
            odometer: 3.5,
            since_gather: 1.0,
            offered: Some(Sighting { task: 4, tile: 9 }),
            gathered: vec![1, 2],
            recovered: Vec::new(),
        };
        let w = observation_to_wire(h(world_to_agent::kind::OBSERVATION), 3, &o);
        assert_eq!(observation_from_wire(&w).unwrap(), o);
        assert_eq!(w.status, status::MEMBER);
        let mut bad = w;
        bad.gathered_len = 99;
        assert!(observation_from_wire(&bad).is_err());
        bad = w;
        bad.offered_tile = NONE;
        assert_eq!(
            observation_from_wire(&bad).unwrap_err().to_string(),
            "field `offered_task` is 4 but `offered_tile` is NONE: both must be NONE or neither"
        );
        bad = w;
        bad.since_gather = f64::INFINITY;
        assert_eq!(
            observation_from_wire(&bad).unwrap_err().to_string(),
            "field `since_gather` is inf, not a finite number"
        );
    }

    #[test]
    fn recovered_round_trip_and_checks() {
        let r = AssignedTask {
            task: 5,
            tile: 77,
            share: 0.4,
            agreed_odometer: 12.0,
        };
        let w = recovered_to_wire(h(world_to_agent::kind::OBSERVATION), 4, &r);
        assert_eq!(w.header.kind, world_to_agent::kind::RECOVERED);
        assert_eq!(w.agent, 4);
        assert_eq!(recovered_from_wire(&w).unwrap(), r);
        for share in [f64::NAN, -0.1, 1.5, f64::INFINITY] {
            let mut bad = w;
            bad.odometer = share;
            assert!(recovered_from_wire(&bad).is_err(), "{share}");
        }
        let mut bad = w;
        bad.offered_task = NONE;
        assert!(recovered_from_wire(&bad).is_err());
        bad = w;
        bad.since_gather = f64::NAN;
        assert!(recovered_from_wire(&bad).is_err());
    }

    #[test]
    fn report_round_trip_with_participants() {
        let r = NegotiationReport {
            hunter: 2,
            task: 11,
            kind: NegotiationKind::Auction,
            participants: vec![0, 5, 70, 1023],
            offers_sent: 0,
            offers_rejected: 0,
            agreement: Some(Agreement {
                hunter: 2,
                gatherer: 70,
                task: 11,
                share_hunter: 0.25,
                share_gatherer: 0.75,
                kind: NegotiationKind::Auction,
            }),
        };
        let w = report_to_wire(h(agent_to_world::kind::REPORT), &r);
        assert_eq!(report_from_wire(&w, 2).unwrap(), r);
        let mut bad = w;
        bad.agr_share_hunter = f64::NAN;
        assert!(matches!(
            report_from_wire(&bad, 2),
            Err(ProtoError::Share { .. })
        ));
    }

    #[test]
    fn announce_and_requests_round_trip() {
        let share = MapShare {
            from: AgentId::hunter(1),
            tile: 5,
            target: Some(9),
        };
        let a = Announcement {
            hunter: 1,
            task: 3,
            tile: 8,
            cost: 12.0,
            first_posted: 4,
        };
        let d = Drop {
            hunter: 1,
            task: 2,
            reason: DropReason::Patience,
        };
        let w = announce_to_wire(
            h(agent_to_world::kind::ANNOUNCE),
            &share,
            Some(&a),
            Some(&d),
        );
        assert_eq!(
            announce_from_wire(&w, AgentId::hunter(1)).unwrap(),
            (share, Some(a), Some(d))
        );
        // A gatherer cannot announce, and the error says so.
        assert_eq!(
            announce_from_wire(&w, AgentId::gatherer(1))
                .unwrap_err()
                .to_string(),
            "field `has_announcement` is set by gatherer:1, but only hunters may set it"
        );
        let mut bad = w;
        bad.ann_cost = -1.0;
        assert_eq!(
            announce_from_wire(&bad, AgentId::hunter(1))
                .unwrap_err()
                .to_string(),
            "field `ann_cost` is -1.0, not a finite number >= 0"
        );
        for r in [
            HunterRequest::Offer {
                task: 1,
                share_gatherer: 0.5,
                index: 2,
            },
            HunterRequest::BidRequest { task: 1 },
            HunterRequest::Award {
                task: 1,
                share_gatherer: 0.1,
            },
            HunterRequest::Regret { task: 1 },
        ] {
            let w = request_to_wire(h(hunter_to_gatherer::kind::REQUEST), 1, &r);
            assert_eq!(request_from_wire(&w).unwrap(), r);
        }
        let mut w = request_to_wire(
            h(hunter_to_gatherer::kind::REQUEST),
            1,
            &HunterRequest::Award {
                task: 1,
                share_gatherer: 0.1,
            },
        );
        w.share_gatherer = 1.5;
        assert!(request_from_wire(&w).is_err());
        for r in [
            GathererResponse::Accept,
            GathererResponse::Reject,
            GathererResponse::Bid(0.3),
            GathererResponse::Ack,
        ] {
            let w = response_to_wire(h(gatherer_to_hunter::kind::RESPONSE), 1, Some(&r));
            assert_eq!(response_from_wire(&w).unwrap(), Some(r));
        }
    }

    #[test]
    fn node_ids_round_trip() {
        for id in [0u128, 1, u64::MAX as u128, u128::MAX, 0x1234 << 70 | 0x99] {
            assert_eq!(node_from_wire(node_to_wire(id)), id);
        }
    }

    #[test]
    fn headers_are_checked() {
        let hd = h(agent_to_world::kind::STEP);
        let e = Expect {
            mission: 42,
            kind: agent_to_world::kind::STEP,
            tick: Some(7),
        };
        assert!(check(&hd, e).is_ok());
        assert!(matches!(
            check(&hd, Expect { mission: 1, ..e }),
            Err(ProtoError::Mission { .. })
        ));
        assert!(matches!(
            check(&hd, Expect { tick: Some(8), ..e }),
            Err(ProtoError::Tick { .. })
        ));
        assert!(matches!(
            check(&hd, Expect { kind: 1, ..e }),
            Err(ProtoError::Kind { .. })
        ));
        let mut old = hd;
        old.version = 0;
        assert!(matches!(check(&old, e), Err(ProtoError::Version { .. })));
        let s = step_to_wire(
            hd,
            &Step {
                tiles: vec![1, 2, 3],
            },
        );
        assert_eq!(step_from_wire(&s).unwrap().tiles, vec![1, 2, 3]);
    }
}
