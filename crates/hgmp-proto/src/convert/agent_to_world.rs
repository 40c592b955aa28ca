//! Agents -> world: announcements and drops, negotiation reports, steps.

use super::*;
use crate::agent_to_world::{ToWorld, role};
use crate::header::Header;
use crate::{MAX_GATHERERS, MAX_STEPS};
use hgmp_model::comms::Tally;
use hgmp_model::messages::{
    AgentId, Agreement, Announcement, Claim, Drop, DropReason, MapShare, NegotiationKind,
    NegotiationReport, Role, Step,
};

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
        NegotiationKind::Claim => 3,
    }
}

fn kind_from_wire(field: &'static str, k: u32) -> Result<NegotiationKind, ProtoError> {
    match k {
        1 => Ok(NegotiationKind::Bargain),
        2 => Ok(NegotiationKind::Auction),
        3 => Ok(NegotiationKind::Claim),
        v => Err(ProtoError::Field {
            field,
            value: v as u64,
        }),
    }
}

/// Phase 4: a hunter's report.
pub fn report_to_wire(h: Header, r: &NegotiationReport) -> Result<ToWorld, ProtoError> {
    let mut m = ToWorld::new(h);
    m.role = role::HUNTER;
    m.index = r.hunter;
    m.rep_task = r.task;
    m.rep_kind = kind_to_wire(r.kind);
    m.rep_offers_sent = r.offers_sent as u32;
    m.rep_offers_rejected = r.offers_rejected as u32;
    for &g in &r.participants {
        if g as usize >= MAX_GATHERERS {
            return Err(ProtoError::TooLarge {
                what: "participant gatherer",
                got: g as usize,
                max: MAX_GATHERERS - 1,
            });
        }
        m.participants[g as usize / 64] |= 1 << (g % 64);
    }
    if let Some(a) = &r.agreement {
        m.has_agreement = 1;
        m.agr_gatherer = a.gatherer;
        m.agr_kind = kind_to_wire(a.kind);
        m.agr_share_hunter = a.share_hunter;
        m.agr_share_gatherer = a.share_gatherer;
    }
    Ok(m)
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
pub fn step_to_wire(h: Header, s: &Step) -> Result<ToWorld, ProtoError> {
    let mut m = ToWorld::new(h);
    let n = s.tiles.len();
    if n > MAX_STEPS {
        return Err(ProtoError::TooLarge {
            what: "a step of tiles",
            got: n,
            max: MAX_STEPS,
        });
    }
    m.steps_len = n as u32;
    m.steps[..n].copy_from_slice(&s.tiles);
    if let Some(c) = s.claim {
        m.has_claim = 1;
        m.claim_hunter = c.hunter;
        m.claim_task = c.task;
        m.claim_share = c.share_gatherer;
    }
    if let Some(t) = &s.tally {
        m.comms = t.to_words();
    }
    Ok(m)
}

pub fn step_from_wire(m: &ToWorld) -> Result<Step, ProtoError> {
    let n = m.steps_len as usize;
    if n > MAX_STEPS {
        return Err(ProtoError::Field {
            field: "steps_len",
            value: n as u64,
        });
    }
    let claim = match m.has_claim {
        0 => None,
        1 => Some(Claim {
            hunter: m.claim_hunter,
            task: m.claim_task,
            share_gatherer: share("claim_share", m.claim_share)?,
        }),
        v => {
            return Err(ProtoError::Field {
                field: "has_claim",
                value: v as u64,
            });
        }
    };
    Ok(Step {
        tiles: m.steps[..n].to_vec(),
        claim,
        tally: (m.comms != [0; hgmp_model::comms::TALLY_WORDS])
            .then(|| Box::new(Tally::from_words(&m.comms))),
    })
}
