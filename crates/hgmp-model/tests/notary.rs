//! The world as notary on an imperfect network (SPEC section 12): an agreement counts only when
//! the hunter (its negotiation report) and the gatherer (the claim in its step) both report it
//! within the timeout; otherwise both are told there is none, the task stays with the hunter,
//! and no task is ever assigned to a gatherer that does not know it.

mod common;

use hgmp_model::comms::Comms;
use hgmp_model::messages::{
    AgentId, Agreement, Claim, NegotiationKind, NegotiationReport, Observation, Settlement, Step,
};
use hgmp_model::params::Params;
use hgmp_model::world::{TaskState, World};

fn small(latency: u32) -> Params {
    let mut p = common::small_world(2);
    p.comms = Comms {
        latency_to_hunter: latency,
        timeout: Comms::default_timeout(latency, 0),
        ..Comms::perfect()
    };
    p
}

fn report(task: u32, gatherer: u32, share_gatherer: f64) -> NegotiationReport {
    NegotiationReport {
        hunter: 0,
        task,
        kind: NegotiationKind::Bargain,
        participants: vec![gatherer],
        offers_sent: 1,
        offers_rejected: 0,
        agreement: Some(Agreement {
            hunter: 0,
            gatherer,
            task,
            share_hunter: 1.0 - share_gatherer,
            share_gatherer,
            kind: NegotiationKind::Bargain,
        }),
    }
}

fn claim(task: u32, share_gatherer: f64) -> Step {
    Step {
        claim: Some(Claim {
            hunter: 0,
            task,
            share_gatherer,
        }),
        ..Step::default()
    }
}

/// The world with hunter 0 holding a task (tick 0 observed); the task.
fn holding(latency: u32) -> (World, u32) {
    let mut w = World::new(&small(latency)).unwrap();
    let task = w.observe()[0]
        .1
        .offered
        .expect("hunter 0 holds a task")
        .task;
    (w, task)
}

/// Close the tick; the next tick's observations.
fn next_tick(w: &mut World) -> Vec<(AgentId, Observation)> {
    w.end_tick();
    w.observe()
}

fn settled(obs: &[(AgentId, Observation)], who: AgentId) -> Vec<Settlement> {
    obs.iter()
        .find(|(id, _)| *id == who)
        .map(|(_, o)| o.settled.clone())
        .unwrap_or_default()
}

const G: AgentId = AgentId {
    role: hgmp_model::messages::Role::Gatherer,
    index: 1,
};

#[test]
fn both_words_in_one_tick_assign_the_task_and_both_are_told() {
    let (mut w, task) = holding(1);
    w.handle_report(&report(task, 1, 0.4)).unwrap();
    // Reported by the hunter only: still held.
    assert_eq!(
        w.tasks()[task as usize].state,
        TaskState::Held { hunter: 0 }
    );
    w.handle_step(G, &claim(task, 0.4)).unwrap();
    let obs = next_tick(&mut w);
    assert_eq!(
        w.tasks()[task as usize].state,
        TaskState::Assigned { agent: G }
    );
    let yes = vec![Settlement { task, agreed: true }];
    assert_eq!(settled(&obs, AgentId::hunter(0)), yes);
    assert_eq!(settled(&obs, G), yes);
    let m = w.report().mission;
    assert_eq!(m.agreements, 1);
    assert_eq!(m.comms.unwrap().voided, 0);
}

#[test]
fn the_gatherers_word_may_come_later_within_the_timeout() {
    // An auction's award reaches the gatherer a tick after the hunter reported.
    let (mut w, task) = holding(1);
    w.handle_report(&report(task, 1, 0.4)).unwrap();
    let obs = next_tick(&mut w);
    assert!(
        settled(&obs, AgentId::hunter(0)).is_empty(),
        "still pending"
    );
    assert_eq!(w.agreements_pending(), 1);
    w.handle_step(G, &claim(task, 0.4)).unwrap();
    next_tick(&mut w);
    assert_eq!(
        w.tasks()[task as usize].state,
        TaskState::Assigned { agent: G }
    );
}

#[test]
fn a_lost_acceptance_leaves_the_task_with_the_hunter_and_the_gatherer_is_told() {
    // The gatherer accepted, its acceptance never reached the hunter: only the claim.
    let (mut w, task) = holding(1);
    w.handle_step(G, &claim(task, 0.4)).unwrap();
    let timeout = w.params().comms.timeout;
    let mut told = Vec::new();
    for _ in 0..=timeout {
        let obs = next_tick(&mut w);
        assert_eq!(
            w.tasks()[task as usize].state,
            TaskState::Held { hunter: 0 },
            "never assigned to a gatherer the hunter did not agree with"
        );
        told.extend(settled(&obs, G));
    }
    assert_eq!(
        told,
        vec![Settlement {
            task,
            agreed: false
        }]
    );
    assert_eq!(w.report().mission.comms.unwrap().voided, 1);
    assert_eq!(w.agreements_pending(), 0);
}

#[test]
fn a_lost_award_leaves_the_task_with_the_hunter_which_is_told() {
    let (mut w, task) = holding(2);
    w.handle_report(&report(task, 1, 0.4)).unwrap();
    let timeout = w.params().comms.timeout;
    let mut told = Vec::new();
    for _ in 0..=timeout {
        let obs = next_tick(&mut w);
        assert_eq!(
            w.tasks()[task as usize].state,
            TaskState::Held { hunter: 0 }
        );
        told.extend(settled(&obs, AgentId::hunter(0)));
    }
    assert_eq!(
        told,
        vec![Settlement {
            task,
            agreed: false
        }]
    );
    assert_eq!(w.report().mission.agreements, 0);
}

#[test]
fn words_that_do_not_match_are_both_voided() {
    let (mut w, task) = holding(1);
    w.handle_report(&report(task, 1, 0.4)).unwrap();
    // The gatherer agreed on another share (an older offer): not the same agreement.
    w.handle_step(G, &claim(task, 0.9)).unwrap();
    for _ in 0..=w.params().comms.timeout {
        next_tick(&mut w);
    }
    assert_eq!(
        w.tasks()[task as usize].state,
        TaskState::Held { hunter: 0 }
    );
    assert_eq!(w.report().mission.comms.unwrap().voided, 2);
}

#[test]
fn a_claim_on_a_perfect_network_is_refused() {
    let mut p = small(0);
    p.comms = Comms::perfect();
    let mut w = World::new(&p).unwrap();
    let task = w.observe()[0].1.offered.unwrap().task;
    let _ = w.handle_step(G, &claim(task, 0.4));
    assert_eq!(w.report().mission.invalid_messages, 1);
    assert_eq!(
        w.tasks()[task as usize].state,
        TaskState::Held { hunter: 0 }
    );
}
