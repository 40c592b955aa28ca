//! A frame and a header from the world, as the tick loop's `on_tick` sees it. Read-only: taking
//! a frame never changes the mission.

use crate::error::RecordError;
use crate::format::{
    AgentFrame, AgentRef, AgreementRec, BoardEntry, DropRec, End, FORMAT_VERSION, Frame, Header,
    KindRec, TaskFrame, TaskStateRec,
};
use crate::writer::Writer;
use hgmp_model::messages::{AgentId, DropReason, NegotiationKind, Role};
use hgmp_model::metrics::Report;
use hgmp_model::metrics::effectiveness;
use hgmp_model::params::Params;
use hgmp_model::world::{TaskState, World};
use std::io::Write;

/// The header of a recording of the mission of `params`, whose agents are `agents` in sender
/// order (`World::agents`).
pub fn header(
    params: &Params,
    agents: impl IntoIterator<Item = AgentId>,
    transport: &str,
) -> Header {
    Header {
        format_version: FORMAT_VERSION,
        protocol_version: hgmp_model::wire::PROTOCOL_VERSION,
        hgmp_version: env!("CARGO_PKG_VERSION").into(),
        seed: params.seed,
        transport: transport.into(),
        params: params.clone(),
        agents: agents.into_iter().map(AgentRef::from).collect(),
    }
}

/// Records a mission from its `on_tick` callback, which cannot fail: the first write error is
/// kept (and recording stops) until [`Recorder::finish`] reports it.
pub struct Recorder<W: Write> {
    writer: Option<Writer<W>>,
    error: Option<RecordError>,
    ticks: u32,
}

impl<W: Write> Recorder<W> {
    pub fn new(writer: Writer<W>) -> Self {
        Recorder {
            writer: Some(writer),
            error: None,
            ticks: 0,
        }
    }

    /// Record the tick that just ended.
    pub fn tick(&mut self, world: &World) {
        if let Some(w) = &mut self.writer {
            match w.frame(&frame(world)) {
                Ok(()) => self.ticks += 1,
                Err(e) => {
                    self.error = Some(e);
                    self.writer = None;
                }
            }
        }
    }

    /// Write the end record with the mission's report (as `--json` writes it).
    pub fn finish(self, params: &Params, report: &Report) -> Result<W, RecordError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let w = self
            .writer
            .expect("a recorder without error has its writer");
        w.end(&End {
            ticks: self.ticks,
            report_json: hgmp_engine::output::to_json(params, report),
        })
    }
}

/// The world after the tick that just ended (call it from `on_tick`).
pub fn frame(world: &World) -> Frame {
    let agents: Vec<AgentId> = world.agents().collect();
    let slot = |id: AgentId| agents.binary_search(&id).map_or(u32::MAX, |i| i as u32);
    let (tasks, holding) = task_frames(world, agents.len(), slot);
    let log = world.last_tick();
    let c = world.counters();
    Frame {
        tick: world.tick().saturating_sub(1),
        digest: world.digest(),
        agents: agent_frames(world, &agents, holding),
        tasks,
        board: world
            .board()
            .iter()
            .map(|a| BoardEntry {
                hunter: a.hunter,
                task: a.task,
                tile: a.tile,
                cost: a.cost,
                first_posted: a.first_posted,
            })
            .collect(),
        agreements: log.agreements.iter().map(agreement_rec).collect(),
        drops: log
            .drops
            .iter()
            .map(|d| DropRec {
                hunter: d.hunter,
                task: d.task,
                reason: match d.reason {
                    DropReason::Unprofitable => 0,
                    DropReason::Patience => 1,
                },
            })
            .collect(),
        gathered: log.gathered.iter().map(|&(a, t)| (slot(a), t)).collect(),
        spawned: log
            .spawned
            .iter()
            .filter_map(|&t| world.tasks().get(t as usize).map(|r| (t, r.tile)))
            .collect(),
        lost: log.lost.iter().map(|&a| slot(a)).collect(),
        events: log
            .events
            .iter()
            .map(|e| crate::events::record(e, slot))
            .collect(),
        gathered_total: c.gathered,
        agreements_total: c.agreements,
        eta_t: c
            .eta_t_per_tick
            .last()
            .copied()
            .unwrap_or_else(|| effectiveness(0, 0.0)),
    }
}

/// The tasks not yet gathered, and the task each of the `n` agents (by slot) holds: a hunter
/// the one it detected, a generalist the one assigned to it.
fn task_frames(
    world: &World,
    n: usize,
    slot: impl Fn(AgentId) -> u32,
) -> (Vec<TaskFrame>, Vec<Option<u32>>) {
    let mut holding = vec![None; n];
    let mut tasks = Vec::new();
    for t in world.tasks() {
        let state = match t.state {
            TaskState::Gathered => continue,
            TaskState::Hidden => TaskStateRec::Hidden,
            TaskState::Held { hunter } => {
                if let Some(h) = holding.get_mut(slot(AgentId::hunter(hunter)) as usize) {
                    *h = Some(t.id);
                }
                TaskStateRec::Held(hunter)
            }
            TaskState::Assigned { agent } => {
                if agent.role == Role::Generalist
                    && let Some(h) = holding.get_mut(slot(agent) as usize)
                {
                    *h = Some(t.id);
                }
                TaskStateRec::Assigned(slot(agent))
            }
        };
        tasks.push(TaskFrame {
            id: t.id,
            tile: t.tile,
            state,
        });
    }
    (tasks, holding)
}

/// Each agent's place, life, held task and books.
fn agent_frames(world: &World, agents: &[AgentId], holding: Vec<Option<u32>>) -> Vec<AgentFrame> {
    agents
        .iter()
        .zip(holding)
        .map(|(&id, holding)| {
            let book = world.book(id).cloned().unwrap_or_default();
            AgentFrame {
                tile: world.position(id).unwrap_or(0),
                alive: world.alive(id).unwrap_or(false),
                holding,
                tasks: book.tasks,
                cost: if id.role == Role::Generalist {
                    book.distance
                } else {
                    book.cost
                },
                distance: book.distance,
            }
        })
        .collect()
}

fn agreement_rec(a: &hgmp_model::messages::Agreement) -> AgreementRec {
    AgreementRec {
        hunter: a.hunter,
        gatherer: a.gatherer,
        task: a.task,
        share_hunter: a.share_hunter,
        share_gatherer: a.share_gatherer,
        kind: match a.kind {
            NegotiationKind::Bargain => KindRec::Bargain,
            NegotiationKind::Auction => KindRec::Auction,
            NegotiationKind::Claim => KindRec::Claim,
        },
    }
}
