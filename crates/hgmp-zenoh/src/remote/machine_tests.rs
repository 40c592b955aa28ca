//! Tests of `machine.rs`: a remote host's bridge's decisions, event by event, with no port and
//! no network (its nodes are a table here).

use super::*;
use hgmp_model::messages::AgentId;
use hgmp_proto::header::{Header, WORLD};
use std::cell::RefCell;

const MISSION: u64 = 0x1234;

/// This host's nodes: which are alive.
#[derive(Default)]
struct Table {
    alive: RefCell<Vec<u128>>,
}

impl Nodes for Table {
    fn alive(&self, id: u128) -> bool {
        self.alive.borrow().contains(&id)
    }
    fn agents_gone(&self) -> bool {
        self.alive.borrow().is_empty()
    }
}

/// Hunter 1 and gatherer 0 (slots 1 and 4) on this host; the stand-ins of the others are
/// nodes 100 + slot; the world's host refuses (or, with `within` zero, is left at once).
fn remote(within: Duration) -> (Remote, Gate, Table) {
    let params = hgmp_config::parse_mission("", std::path::Path::new("."), &[])
        .unwrap()
        .params;
    let local = [AgentId::hunter(1), AgentId::gatherer(0)];
    let here: Vec<bool> = params.agents().iter().map(|a| local.contains(a)).collect();
    let mut gate = Gate::new(MISSION, params, here.clone());
    for s in [0, 2, 3, 5] {
        gate.stand_in(s, 100 + s as u128);
    }
    (
        Remote::new(&here, Rejoin::new(within, vec![])),
        gate,
        Table::default(),
    )
}

fn on(r: &mut Remote, g: &mut Gate, t: &Table, e: Event) -> Vec<Action> {
    let mut out = Vec::new();
    r.on(g, t, e, &mut out);
    out
}

fn phase_frame(mission: u64, sender: u32, p: u32) -> Frame {
    Frame::Phase(Phase {
        header: Header::new(mission, 7, sender, 0),
        phase: p,
        items: 0,
    })
}

#[test]
fn only_the_worlds_frames_come_down_and_observations_name_this_hosts_nodes() {
    let (mut r, mut g, t) = remote(Duration::from_secs(60));
    let p = phase_frame(MISSION, WORLD, phase::OBSERVE);
    assert!(matches!(
        on(&mut r, &mut g, &t, Event::Down(Ok(p)))[..],
        [Action::Phase(_)]
    ));
    let forged = phase_frame(MISSION, 3, phase::OBSERVE);
    assert!(on(&mut r, &mut g, &t, Event::Down(Ok(forged))).is_empty());
    let other = phase_frame(MISSION + 1, WORLD, phase::OBSERVE);
    assert!(on(&mut r, &mut g, &t, Event::Down(Ok(other))).is_empty());
    assert!(on(&mut r, &mut g, &t, Event::Down(Err(CodecError::Empty))).is_empty());
    let up = Frame::Up(Box::new(ToWorld::new(Header::new(
        MISSION,
        7,
        1,
        kind::STEP,
    ))));
    assert!(on(&mut r, &mut g, &t, Event::Down(Ok(up))).is_empty());
    assert_eq!(g.refused, 4);
    g.nodes[1] = 11;
    let obs = (0..6u32)
        .map(|agent| ObservationWire {
            header: Header::new(MISSION, 7, WORLD, 0),
            agent,
            ..Default::default()
        })
        .collect();
    let out = on(&mut r, &mut g, &t, Event::Down(Ok(Frame::Obs(obs))));
    let [Action::Obs(v)] = &out[..] else {
        panic!("{out:?}")
    };
    let nodes: Vec<u128> = v
        .iter()
        .map(|w| hgmp_proto::convert::node_from_wire(w.node))
        .collect();
    assert_eq!(nodes, [100, 11, 102, 103, 0, 105]);
    // An empty board is the world's too (nothing in it to check).
    let board = on(&mut r, &mut g, &t, Event::Down(Ok(Frame::Board(vec![]))));
    assert_eq!(board, [Action::Board(vec![])]);
}

#[test]
fn an_agent_here_goes_up_from_its_node_and_a_join_brings_its_token_back() {
    let (mut r, mut g, t) = remote(Duration::from_secs(60));
    let msg = |slot, k| Box::new(ToWorld::new(Header::new(MISSION, 0, slot, k)));
    let out = on(&mut r, &mut g, &t, Event::Local(msg(1, kind::JOIN), 11));
    // Its token was declared at the start: only the frame goes up.
    assert!(matches!(out[..], [Action::Up(1, Frame::Up(_))]));
    assert!(on(&mut r, &mut g, &t, Event::Local(msg(1, kind::STEP), 12)).is_empty());
    assert_eq!(g.refused, 1);
    // Its node dies: the token goes at the next look, and comes back before its next JOIN.
    let now = Instant::now();
    let out = on(&mut r, &mut g, &t, Event::Idle { now, stop: false });
    assert_eq!(out, [Action::Drop(1)]);
    let out = on(&mut r, &mut g, &t, Event::Local(msg(1, kind::JOIN), 12));
    assert!(matches!(
        out[..],
        [Action::Declare(1), Action::Up(1, Frame::Up(_))]
    ));
    // Readiness of this host's gatherer goes up on its own key.
    let w = ReadinessWire {
        header: Header::new(MISSION, 0, 4, 0),
        ..Default::default()
    };
    assert_eq!(
        on(&mut r, &mut g, &t, Event::Ready(w)),
        [Action::Up(4, Frame::Ready(w))]
    );
    // So do its peer messages; a stand-in's are not this host's to send.
    let p = |sender| PeerWire {
        header: Header::new(MISSION, 0, sender, 0),
        from: 0,
        to: 1,
        entries: 1,
        ..Default::default()
    };
    assert_eq!(
        on(&mut r, &mut g, &t, Event::Peer(vec![p(4)])),
        [Action::Up(4, Frame::Peer(vec![p(4)]))]
    );
    assert!(on(&mut r, &mut g, &t, Event::Peer(vec![p(5)])).is_empty());
    assert!(on(&mut r, &mut g, &t, Event::Peer(vec![])).is_empty());
    // Peer messages from elsewhere come down to be routed (the gate checks them there).
    let down = Event::Down(Ok(Frame::Peer(vec![p(5)])));
    assert_eq!(on(&mut r, &mut g, &t, down), [Action::Peer(vec![p(5)])]);
}

#[test]
fn a_world_out_of_reach_is_waited_for_and_left_when_it_is_gone() {
    let (mut r, mut g, t) = remote(Duration::from_millis(50));
    let now = Instant::now();
    assert!(
        on(&mut r, &mut g, &t, Event::World(false)).is_empty(),
        "waits"
    );
    assert!(on(&mut r, &mut g, &t, Event::Round(now)).is_empty());
    // Its phases again: back, with no need for its token.
    let p = phase_frame(MISSION, WORLD, phase::MOVE);
    on(&mut r, &mut g, &t, Event::Down(Ok(p)));
    let later = Instant::now() + Duration::from_secs(1);
    assert!(
        on(&mut r, &mut g, &t, Event::Round(later)).is_empty(),
        "not cut off"
    );
    on(&mut r, &mut g, &t, Event::World(false));
    let out = on(
        &mut r,
        &mut g,
        &t,
        Event::Round(Instant::now() + Duration::from_secs(1)),
    );
    assert_eq!(out, [Action::Abort], "too long");
    // Left: the token's coming and going change nothing now, and the bridge goes once this
    // host's agents left.
    assert!(on(&mut r, &mut g, &t, Event::World(false)).is_empty());
    t.alive.borrow_mut().push(11);
    g.nodes[1] = 11;
    let idle = |now| Event::Idle { now, stop: false };
    assert!(on(&mut r, &mut g, &t, idle(Instant::now())).is_empty());
    t.alive.borrow_mut().clear();
    let out = on(
        &mut r,
        &mut g,
        &t,
        idle(Instant::now() + Duration::from_secs(1)),
    );
    assert_eq!(out.last(), Some(&Action::Finish));
}

#[test]
fn a_bridge_told_to_leave_at_once_aborts_and_goes_after_the_end() {
    let (mut r, mut g, t) = remote(Duration::ZERO);
    assert_eq!(on(&mut r, &mut g, &t, Event::World(false)), [Action::Abort]);
    let now = Instant::now();
    t.alive.borrow_mut().push(7);
    assert!(on(&mut r, &mut g, &t, Event::Idle { now, stop: false }).is_empty());
    let out = on(
        &mut r,
        &mut g,
        &t,
        Event::Idle {
            now: now + LEAVE * 2,
            stop: false,
        },
    );
    assert_eq!(out, [Action::Finish]);
    let (mut r, mut g, t) = remote(Duration::ZERO);
    let out = on(&mut r, &mut g, &t, Event::Idle { now, stop: true });
    assert_eq!(out, [Action::Finish]);
}
