//! Model messages to wire messages and back. Decoding checks everything a receiver can check
//! without state: header (mission, version, kind, tick), enum tags, lengths, ranges of shares
//! and bids. What fits the receiver's state is for the state machines to judge.
//!
//! One module per direction, as the wire types: `world_to_agent`, `agent_to_world`,
//! `hunter_to_gatherer`, `gatherer_to_hunter`; the checks they share live here, and every
//! conversion is re-exported here (`convert::observation_to_wire`, ...).

use crate::agent_to_world::role;
use crate::header::Header;
use crate::{NONE, PROTOCOL_VERSION};
use hgmp_model::messages::{AgentId, Announcement, Drop, MapShare, Role};
use thiserror::Error;

mod agent_to_world;
mod gatherer_to_gatherer;
mod gatherer_to_hunter;
mod hunter_to_gatherer;
mod world_to_agent;

pub use agent_to_world::*;
pub use gatherer_to_gatherer::*;
pub use gatherer_to_hunter::*;
pub use hunter_to_gatherer::*;
pub use world_to_agent::*;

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
    /// A model message that does not fit its wire type (never for parameters within
    /// `hgmp_model::limits`; a message is never cut short silently).
    #[error("{what} {got} does not fit the wire (at most {max})")]
    TooLarge {
        what: &'static str,
        got: usize,
        max: usize,
    },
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

/// An iceoryx2 node id (`UniqueNodeId::value`) as [`ObservationWire::node`].
pub fn node_to_wire(id: u128) -> [u64; 2] {
    [id as u64, (id >> 64) as u64]
}

/// [`ObservationWire::node`] as a node id (0: none).
pub fn node_from_wire(w: [u64; 2]) -> u128 {
    w[0] as u128 | (w[1] as u128) << 64
}

// ---- agent -> world

/// Decoded phase 2 message of the agent `from`.
pub type Announced = (MapShare, Option<Announcement>, Option<Drop>);

// ---- gatherer <-> hunter

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world_to_agent::status;
    use crate::{agent_to_world, gatherer_to_hunter, hunter_to_gatherer, world_to_agent};
    use hgmp_model::messages::*;

    fn h(kind: u16) -> Header {
        Header::new(42, 7, 3, kind)
    }

    #[test]
    fn peer_messages_and_costs_round_trip_and_bad_ones_are_refused() {
        let msgs = vec![
            PeerMessage {
                from: 1,
                to: Some(0),
                entries: vec![PeerEntry {
                    task: 3,
                    agent: 1,
                    tick: 9,
                    value: -2.5,
                }],
            },
            PeerMessage {
                from: 1,
                to: Some(2),
                entries: Vec::new(),
            },
        ];
        let mut w = peers_to_wire(h(crate::gatherer_to_gatherer::kind::PEER), &msgs);
        assert_eq!(peers_from_wire(&w).unwrap(), msgs);
        w[0].value = f64::NAN;
        assert!(peers_from_wire(&w).is_err());
        w[0].value = 1.0;
        w[0].entries = 5;
        assert!(peers_from_wire(&w).is_err());
        let r = response_to_wire(h(1), 0, Some(&GathererResponse::Cost(4.5)));
        assert_eq!(
            response_from_wire(&r).unwrap(),
            Some(GathererResponse::Cost(4.5))
        );
        let mut bad = r;
        bad.bid = -1.0;
        assert!(response_from_wire(&bad).is_err());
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
            settled: Vec::new(),
            assigned: Vec::new(),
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
        let w = report_to_wire(h(agent_to_world::kind::REPORT), &r).unwrap();
        assert_eq!(report_from_wire(&w, 2).unwrap(), r);
        // A gatherer beyond the wire's bit set is an error, never dropped silently.
        let mut far = r.clone();
        far.participants.push(crate::MAX_GATHERERS as u32);
        assert!(matches!(
            report_to_wire(h(agent_to_world::kind::REPORT), &far),
            Err(ProtoError::TooLarge { .. })
        ));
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
        let s = step_to_wire(hd, &Step::through(vec![1, 2, 3])).unwrap();
        assert_eq!(step_from_wire(&s).unwrap().tiles, vec![1, 2, 3]);
        // More tiles than the wire holds: an error, not a shorter step.
        let long = Step::through(vec![1; crate::MAX_STEPS + 1]);
        assert!(matches!(
            step_to_wire(hd, &long),
            Err(ProtoError::TooLarge { .. })
        ));
    }
}
