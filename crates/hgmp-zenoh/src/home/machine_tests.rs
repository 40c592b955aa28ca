//! Tests of `machine.rs`: the world's host's bridge's decisions, event by event, with no port
//! and no network.

use super::*;
use hgmp_proto::header::Header;
use hgmp_proto::world_to_agent::Phase;

/// The default team (hunters 0-3 in slots 0-3, gatherers 0-1 in slots 4-5), gatherer 1 and
/// hunter 3 on another host, and its gate (their stand-ins are nodes 41 and 43).
fn home() -> (Home, Gate, u64) {
    let params = hgmp_config::parse_mission("", std::path::Path::new("."), &[])
        .unwrap()
        .params;
    let remote = [AgentId::gatherer(1), AgentId::hunter(3)];
    let here = params
        .agents()
        .iter()
        .map(|a| !remote.contains(a))
        .collect();
    let mission = 0x1234;
    let mut gate = Gate::new(mission, params.clone(), here);
    gate.stand_in(5, 41);
    gate.stand_in(3, 43);
    (Home::new(&params, &remote), gate, mission)
}

fn join(mission: u64, slot: u32) -> ToWorld {
    let mut m = ToWorld::new(Header::new(mission, 0, slot, kind::JOIN));
    m.pid_or_phase = 777;
    m
}

#[test]
fn an_agent_elsewhere_speaks_only_on_its_own_key_and_its_join_has_no_pid() {
    let (mut h, mut g, mission) = home();
    let m = join(mission, 5);
    let a = h.on(&mut g, Event::Up(Some(5), Ok(Frame::Up(Box::new(m)))));
    let Some(Action::ToWorld(sent)) = a else {
        panic!("{a:?}")
    };
    assert_eq!((sent.header.sender, sent.pid_or_phase), (5, 0));
    assert_eq!(g.refused, 0);
    // Another slot's key, a slot of this host, a key with no slot, bytes that are no frame,
    // a world's frame sent up: each refused.
    let other = Frame::Up(Box::new(join(mission, 3)));
    assert_eq!(h.on(&mut g, Event::Up(Some(5), Ok(other))), None);
    let local = Frame::Up(Box::new(join(mission, 0)));
    assert_eq!(h.on(&mut g, Event::Up(Some(0), Ok(local))), None);
    let nokey = Frame::Up(Box::new(join(mission, 5)));
    assert_eq!(h.on(&mut g, Event::Up(None, Ok(nokey))), None);
    assert_eq!(
        h.on(&mut g, Event::Up(Some(5), Err(CodecError::Empty))),
        None
    );
    let phase = Frame::Phase(Phase::default());
    assert_eq!(h.on(&mut g, Event::Up(None, Ok(phase))), None);
    assert_eq!(g.refused, 5);
}

#[test]
fn readiness_from_elsewhere_is_handed_on_to_be_routed() {
    let (mut h, mut g, mission) = home();
    let w = ReadinessWire {
        header: Header::new(mission, 4, 5, 0),
        gatherer: 1,
        hunter: 0,
        task: 2,
        _reserved: 0,
    };
    assert_eq!(
        h.on(&mut g, Event::Up(Some(5), Ok(Frame::Ready(w)))),
        Some(Action::Ready(w))
    );
}

#[test]
fn peer_messages_from_elsewhere_are_handed_on_only_for_a_slot_stood_in_for_on_its_key() {
    let (mut h, mut g, mission) = home();
    let w = |sender| PeerWire {
        header: Header::new(mission, 4, sender, 0),
        from: 1,
        to: 0,
        entries: 1,
        ..Default::default()
    };
    assert_eq!(
        h.on(&mut g, Event::Up(Some(5), Ok(Frame::Peer(vec![w(5)])))),
        Some(Action::Peer(vec![w(5)]))
    );
    assert_eq!(g.refused, 0);
    // Another slot's key, a slot of this host (on its own key), an empty slice: refused.
    assert_eq!(
        h.on(&mut g, Event::Up(Some(3), Ok(Frame::Peer(vec![w(5)])))),
        None
    );
    assert_eq!(
        h.on(&mut g, Event::Up(Some(4), Ok(Frame::Peer(vec![w(4)])))),
        None
    );
    assert_eq!(
        h.on(&mut g, Event::Up(Some(5), Ok(Frame::Peer(vec![])))),
        None
    );
    assert_eq!(g.refused, 3);
}

#[test]
fn a_slot_is_gone_when_its_last_token_goes_and_back_when_one_comes() {
    let (mut h, mut g, _) = home();
    let token = |slot, came| Event::Token(Token::Agent(slot), came);
    let back = Some(Action::Away {
        slot: 5,
        gone: false,
    });
    assert_eq!(h.on(&mut g, token(5, true)), back);
    // Two links held it for a moment (a host that reconnected): the first going is no loss.
    assert_eq!(h.on(&mut g, token(5, true)), back);
    assert_eq!(h.on(&mut g, token(5, false)), None);
    assert_eq!(
        h.on(&mut g, token(5, false)),
        Some(Action::Away {
            slot: 5,
            gone: true
        })
    );
    assert_eq!(h.on(&mut g, token(5, true)), back);
    // A token for a slot of this host, or of no slot of the mission, is noise.
    assert_eq!(h.on(&mut g, token(0, false)), None);
    assert_eq!(h.on(&mut g, token(99, false)), None);
    assert_eq!(g.refused, 0);
    assert_eq!(h.on(&mut g, Event::Token(Token::Stray, true)), None);
    assert_eq!(g.refused, 1);
}

#[test]
fn the_bridge_lets_go_once_the_mission_ended_and_the_hosts_went_or_after_the_linger() {
    let (mut h, mut g, _) = home();
    let t0 = Instant::now();
    let idle = |now, stop| Event::Idle { now, stop };
    assert_eq!(h.on(&mut g, idle(t0, false)), None);
    assert_eq!(h.on(&mut g, idle(t0, true)), Some(Action::Finish));
    h.on(&mut g, Event::Token(Token::Host, true));
    h.on(&mut g, Event::Phase(phase::MOVE));
    assert_eq!(
        h.on(&mut g, idle(t0 + LINGER * 2, false)),
        None,
        "not ended"
    );
    h.on(&mut g, Event::Phase(phase::FINISH));
    let ended = Instant::now();
    assert_eq!(h.on(&mut g, idle(ended, false)), None, "a host is still up");
    assert_eq!(
        h.on(
            &mut g,
            idle(ended + LINGER + Duration::from_millis(1), false)
        ),
        Some(Action::Finish)
    );
    h.on(&mut g, Event::Token(Token::Host, false));
    assert_eq!(h.on(&mut g, idle(ended, false)), Some(Action::Finish));
}
