//! Random fault cases: a random mission (`missions::params`) under a random fault schedule
//! (kills at any phase, crashes, stops with and without their continue, silences, rejoins), a
//! restart rule with backoff, a recovery window and, for the hunter-and-gatherer scheme, a
//! latency; and the check that plays one in-process and holds the task rules at every tick.
//! The engine's property test and the binary's soak (bin/hgmp/tests/soak.rs includes this
//! file) draw and check the same cases.

use hgmp_engine::inproc::InProc;
use hgmp_engine::playbook::Playbook;
use hgmp_model::comms::Comms;
use hgmp_model::fault_plan::{FaultPlan, RejoinRule};
use hgmp_model::faults::{Cut, FaultEvent, FaultKind};
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::{Params, Scheme};
use hgmp_model::world::{TaskState, World};
use proptest::prelude::*;

/// A mission, its fault schedule and the restart rule of every agent.
#[derive(Clone, Debug)]
pub struct FaultCase {
    pub params: Params,
    pub schedule: Vec<FaultEvent>,
    pub rule: RejoinRule,
}

impl FaultCase {
    /// The plan the case plays.
    pub fn plan(&self) -> FaultPlan {
        let p = &self.params;
        FaultPlan::new(&p.agents(), self.schedule.clone(), p.iterations, |_| {
            self.rule
        })
    }
}

/// One fault drawn for a mission: when (a share of its ticks), whom (an index into its team),
/// what, how long, where in its tick.
type Drawn = (f64, usize, usize, u32, usize);

/// Random cases (some of whose missions `World::new` refuses: the caller skips those).
pub fn case() -> impl Strategy<Value = FaultCase> {
    (
        super::missions::params(),
        faults(),
        rule(),
        0u32..8,
        0u32..3,
    )
        .prop_map(|(mut p, drawn, rule, window, latency)| {
            p.recovery_window = window;
            if latency > 0 && p.scheme == Scheme::HunterGatherer {
                p.comms.latency_to_hunter = latency;
                p.comms.timeout = Comms::default_timeout(latency, 0);
            }
            let schedule = schedule(&p, &p.agents(), &drawn);
            FaultCase {
                params: p,
                schedule,
                rule,
            }
        })
}

fn faults() -> impl Strategy<Value = Vec<Drawn>> {
    prop::collection::vec(
        (0.0f64..1.0, 0usize..64, 0usize..6, 1u32..30, 0usize..6),
        0..8,
    )
}

fn rule() -> impl Strategy<Value = RejoinRule> {
    (prop::bool::ANY, 0u32..4, 0u32..4).prop_map(|(restart, max, backoff_ticks)| RejoinRule {
        restart,
        max,
        backoff_ticks,
    })
}

fn schedule(p: &Params, team: &[AgentId], drawn: &[Drawn]) -> Vec<FaultEvent> {
    drawn
        .iter()
        .map(|&(when, who, kind, duration, phase)| {
            let kind = FaultKind::ALL[kind];
            FaultEvent {
                tick: ((when * p.iterations as f64) as u32).min(p.iterations - 1),
                agent: team[who % team.len()],
                kind,
                duration: matches!(kind, FaultKind::Stop | FaultKind::Silence).then_some(duration),
                phase: if kind == FaultKind::Kill {
                    Cut::ALL[phase]
                } else {
                    Cut::Observe
                },
            }
        })
        .collect()
}

/// Run the mission of `world` (made from `p`) under `plan`, checking at every tick (panics on
/// a break): the task-state invariant holds, nothing is lost or counted twice, nothing is held
/// by or assigned to a lost agent once its recovery window is over, an absent agent does not
/// move. Whether the mission lost an agent.
pub fn check(p: &Params, mut world: World, plan: FaultPlan) -> bool {
    world.check_every_tick(true);
    let team = p.agents();
    let mut t = InProc::new(&world).playing(Playbook::Plan(plan));
    // The tick each lost agent was lost in; where each absent agent stands.
    let mut lost: Vec<Option<u32>> = vec![None; team.len()];
    let mut absent_at: Vec<Option<u32>> = vec![None; team.len()];
    let mut faulted = false;
    let report = hgmp_engine::run(&mut world, &mut t, |w| {
        let tick = w.tick() - 1;
        w.check_invariant()
            .unwrap_or_else(|e| panic!("tick {tick}: {e}"));
        let tally = w.tally();
        assert_eq!((tally.lost, tally.duplicated), (0, 0), "tick {tick}");
        for (k, &id) in team.iter().enumerate() {
            match (w.alive(id), lost[k]) {
                (Some(false), None) => {
                    lost[k] = Some(tick);
                    faulted = true;
                }
                (Some(true), Some(_)) => lost[k] = None,
                _ => {}
            }
            if let Some(since) = lost[k] {
                // A hunter's or generalist's go back at once, a gatherer's after its window.
                let window = if id.role == Role::Gatherer {
                    p.recovery_window
                } else {
                    0
                };
                if tick >= since + window {
                    assert_eq!(theirs(w, id), 0, "tick {tick}: {id}, lost in {since}");
                }
            }
            match (w.absent(id), absent_at[k]) {
                (Some(true), None) => absent_at[k] = w.position(id),
                (Some(true), Some(tile)) => {
                    assert_eq!(w.position(id), Some(tile), "tick {tick}: absent {id} moved");
                }
                _ => absent_at[k] = None,
            }
        }
    })
    .unwrap();
    assert_eq!(report.tasks.invariant_breaks, 0);
    assert!(report.degraded.is_empty());
    let f = &report.faults;
    assert_eq!(f.detected as usize, f.detections.len());
    assert_eq!(report.mission.agents_lost, f.detected);
    assert_eq!(report.mission.agents_rejoined as usize, f.recoveries.len());
    faulted
}

/// The tasks `id` holds, is assigned or has claimed.
fn theirs(w: &World, id: AgentId) -> usize {
    w.tasks()
        .iter()
        .filter(|task| match task.state {
            TaskState::Held { hunter } => AgentId::hunter(hunter) == id,
            TaskState::Assigned { agent } => agent == id,
            _ => false,
        })
        .count()
}
