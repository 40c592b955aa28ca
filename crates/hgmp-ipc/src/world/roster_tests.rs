//! The roster's rules, without iceoryx2 or processes: nodes are numbers, and whether a process
//! lives is what the test says.

use super::*;

fn team() -> Roster {
    Roster::new(vec![
        AgentId::hunter(0),
        AgentId::hunter(1),
        AgentId::gatherer(0),
    ])
}

fn proc(pid: u32) -> Option<ProcId> {
    Some(ProcId { pid, start: 7 })
}

const ALIVE: fn(&ProcId) -> bool = |_| true;
const DEAD: fn(&ProcId) -> bool = |_| false;

#[test]
fn a_join_names_a_slot_by_sender_role_and_index() {
    let r = team();
    assert_eq!(r.join_slot(2, Some(Role::Gatherer), 0), Some(2));
    assert_eq!(r.join_slot(2, Some(Role::Hunter), 0), None);
    assert_eq!(r.join_slot(1, Some(Role::Hunter), 0), None);
    assert_eq!(r.join_slot(3, Some(Role::Hunter), 3), None);
    assert_eq!(r.join_slot(0, None, 0), None);
    assert_eq!(r.slot_of(AgentId::gatherer(0)), Some(2));
    assert_eq!(r.slot_of(AgentId::gatherer(1)), None);
}

#[test]
fn first_join_wins_until_its_process_dies() {
    let mut r = team();
    assert!(r.may_join(0, 10, ALIVE));
    assert!(r.bind(0, 10, 100, proc(100)));
    assert!(r.may_join(0, 10, ALIVE), "the same node may join again");
    assert!(!r.may_join(0, 11, ALIVE), "another node is refused");
    assert!(r.may_join(0, 11, DEAD), "unless the first process is dead");
    assert!(r.from_joined(0, 10) && !r.from_joined(0, 11) && !r.from_joined(1, 10));
    assert_eq!(r.slot_of_node(10), Some(0));
    // A process that is gone already is not bound; one without a pid (0) is.
    assert!(!r.bind(1, 12, 101, None));
    assert_eq!(r.node(1), None);
    assert!(r.bind(1, 12, 0, None));
    assert_eq!(r.missing(), vec![AgentId::gatherer(0)]);
    assert!(!r.all_joined());
    assert!(r.bind(2, 13, 102, proc(102)));
    assert!(r.all_joined());
    assert_eq!(r.pids(), vec![100, 0, 102]);
    assert_eq!(r.exited(DEAD), vec![0, 2], "slot 1 has no process to check");
    assert!(r.unbind(2));
    assert!(!r.unbind(2));
    assert_eq!(r.missing(), vec![AgentId::gatherer(0)]);
}

#[test]
fn the_launcher_speaks_of_the_process_a_slot_is_bound_to() {
    let mut r = team();
    r.bind(0, 10, 100, proc(100));
    assert_eq!(r.launcher_saw_exit(AgentId::hunter(0), 100), Some(0));
    // An older process of the slot, or one that never joined.
    assert_eq!(r.launcher_saw_exit(AgentId::hunter(0), 99), None);
    assert_eq!(r.launcher_saw_exit(AgentId::gatherer(0), 5), None);
    assert_eq!(r.launcher_saw_exit(AgentId::gatherer(4), 5), None);
    assert_eq!(
        r.died_unjoined(),
        &[AgentId::hunter(0), AgentId::gatherer(0)]
    );
    r.forget_unjoined(|a| a.role == Role::Hunter);
    assert_eq!(r.died_unjoined(), &[AgentId::gatherer(0)]);
    // A JOIN of that agent forgets its death.
    assert!(!r.stash_join(Some(2), 20, 200));
    assert!(r.died_unjoined().is_empty());
}

#[test]
fn three_deadlines_in_a_row_lose_an_agent() {
    let mut r = team();
    assert!(!r.miss(1, 4, "observe"));
    r.answered(1);
    assert!(!r.miss(1, 5, "observe"));
    assert!(!r.miss(1, 6, "ready"));
    assert!(r.miss(1, 7, "move"));
    assert!(r.is_lost(1));
    assert_eq!(r.misses.len(), 4);
    assert_eq!(
        r.losses,
        vec![Loss {
            agent: AgentId::hunter(1),
            tick: 7,
            why: "no reply in 3 phases in a row",
            how: supervise::DEADLINE,
        }]
    );
    assert_eq!(r.expected(|_| true), vec![true, false, true]);
    assert_eq!(
        r.expected(|a| a.role == Role::Hunter),
        vec![true, false, false]
    );
    assert_eq!(r.lost_agents(), vec![AgentId::hunter(1)]);
}

#[test]
fn a_lost_slot_comes_back_with_a_fresh_account() {
    let mut r = team();
    r.bind(2, 10, 100, proc(100));
    r.said(2, 5, 2);
    assert!(r.lose(2, 3, supervise::DEAD_NODE));
    assert!(!r.lose(2, 3, supervise::EXITED), "lost once");
    assert_eq!(
        r.losses[0].why,
        "its process died (iceoryx2 dead-node detection)"
    );
    // Not yet handed to the model: a JOIN is refused.
    assert!(!r.stash_join(Some(2), 11, 101));
    assert_eq!(r.take_lost(), vec![AgentId::gatherer(0)]);
    assert!(r.take_lost().is_empty());
    assert!(!r.stash_join(None, 11, 101), "a JOIN naming no slot");
    assert!(!r.stash_join(Some(0), 11, 101), "a slot that is not lost");
    assert!(r.stash_join(Some(2), 11, 101));
    // A process gone before the tick starts is not taken in.
    assert!(r.stash_join(Some(2), 12, 102));
    let back = r.admit(4, |pid| (pid == 102).then_some(ProcId { pid, start: 1 }));
    assert_eq!(back, vec![AgentId::gatherer(0)]);
    assert!(!r.is_lost(2));
    assert_eq!(r.node(2), Some(12));
    r.mark_restarted(&[AgentId::gatherer(0)]);
    assert_eq!(r.take_rejoined(), vec![(2, true)]);
    assert!(r.take_rejoined().is_empty());
    // The new process counts from zero; what the old one refused is kept.
    r.said(2, 1, 1);
    assert_eq!(r.refused(10), 16);
    assert_eq!(r.unanswered, vec![(AgentId::gatherer(0), 3)]);
}

#[test]
fn counts_are_running_totals() {
    let mut r = team();
    r.said(0, 2, 1);
    r.said(0, 2, 1);
    r.said(0, 1, 4);
    r.said(1, 0, 2);
    assert_eq!(r.refused(0), 2);
    assert_eq!(r.refused(u32::MAX), u32::MAX);
    assert_eq!(
        r.unanswered,
        vec![(AgentId::hunter(0), 4), (AgentId::hunter(1), 2)]
    );
}

#[test]
fn all_lost_waits_for_a_join_in_hand() {
    let mut r = team();
    for slot in 0..3 {
        assert!(r.lose(slot, 9, supervise::EXITED));
    }
    assert!(r.all_lost());
    r.take_lost();
    assert!(r.stash_join(Some(0), 1, 0));
    assert!(!r.all_lost());
    assert_eq!(r.admit(10, |_| None), vec![AgentId::hunter(0)]);
    assert!(!r.all_lost());
    assert_eq!(
        r.last_loss_of(AgentId::gatherer(0)).map(|l| l.tick),
        Some(9)
    );
}
