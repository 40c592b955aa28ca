//! World -> agents: observations (with the tasks handed back to a rejoining gatherer) and the
//! board (announcements and map shares).

use super::*;
use crate::header::Header;
use crate::world_to_agent::{self, BoardItem, ObservationWire, item, status};
use crate::{MAX_GATHERED, NONE};
use hgmp_model::messages::{
    AgentId, Announcement, AssignedTask, MapShare, Observation, Settlement, Sighting,
};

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

/// A task the central planner assigned to the gatherer of `agent` (slot): as
/// [`recovered_to_wire`], of kind `ASSIGNED` (decoded by [`recovered_from_wire`]).
pub fn assigned_to_wire(h: Header, agent: u32, r: &AssignedTask) -> ObservationWire {
    let mut w = recovered_to_wire(h, agent, r);
    w.header.kind = world_to_agent::kind::ASSIGNED;
    w
}

/// The world's word on an agreement of the agent of `agent` (slot): an extra entry of the
/// observation slice; `_reserved` is 1 for agreed, 2 for voided.
pub fn settled_to_wire(h: Header, agent: u32, s: &Settlement) -> ObservationWire {
    ObservationWire {
        header: Header {
            kind: world_to_agent::kind::SETTLED,
            ..h
        },
        agent,
        tile: NONE,
        odometer: 0.0,
        since_gather: 0.0,
        offered_task: s.task,
        offered_tile: NONE,
        gathered_len: 0,
        gathered: [NONE; MAX_GATHERED],
        status: status::MEMBER,
        _reserved: if s.agreed { 1 } else { 2 },
        node: [0; 2],
    }
}

/// Decode an entry of [`settled_to_wire`].
pub fn settled_from_wire(w: &ObservationWire) -> Result<Settlement, ProtoError> {
    let agreed = match w._reserved {
        1 => true,
        2 => false,
        v => {
            return Err(ProtoError::Field {
                field: "settled",
                value: v as u64,
            });
        }
    };
    if w.offered_task == NONE {
        return Err(ProtoError::Field {
            field: "offered_task",
            value: w.offered_task as u64,
        });
    }
    Ok(Settlement {
        task: w.offered_task,
        agreed,
    })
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
        settled: Vec::new(),
        assigned: Vec::new(),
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

/// An entry of phase 4's list of the hunters involved ([`item::INVOLVED`]).
pub fn involved_to_item(h: Header, slot: u32) -> BoardItem {
    BoardItem {
        header: h,
        item: item::INVOLVED,
        agent: slot,
        task: NONE,
        tile: NONE,
        extra: NONE,
        _reserved: 0,
        cost: 0.0,
    }
}

/// Whether a sample of `board` is phase 4's list of the hunters involved (its items are all
/// [`item::INVOLVED`]), not a board.
pub fn is_involved_list(items: &[BoardItem]) -> bool {
    items.first().is_some_and(|w| w.item == item::INVOLVED)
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
