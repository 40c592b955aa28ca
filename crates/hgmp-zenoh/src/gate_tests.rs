//! Tests of `gate.rs`: who may speak for which slot, from this host and from the network.

use super::*;

const MISSION: u64 = 0x1234;

/// The default team (hunters 0-3 in slots 0-3, gatherers 0-1 in slots 4-5) with hunter 3 and
/// gatherer 1 elsewhere (stand-ins 43 and 45); hunter 0 and gatherer 0 joined from nodes 10
/// and 14.
fn gate() -> Gate {
    let params = hgmp_config::parse_mission("", std::path::Path::new("."), &[])
        .unwrap()
        .params;
    let away = [AgentId::hunter(3), AgentId::gatherer(1)];
    let here = params.agents().iter().map(|a| !away.contains(a)).collect();
    let mut g = Gate::new(MISSION, params, here);
    g.stand_in(3, 43);
    g.stand_in(5, 45);
    g.nodes[0] = 10;
    g.nodes[4] = 14;
    g
}

fn ready(mission: u64, sender: u32, gatherer: u32, hunter: u32) -> ReadinessWire {
    ReadinessWire {
        header: Header::new(mission, 1, sender, gatherer_to_hunter::kind::READINESS),
        gatherer,
        hunter,
        task: 0,
        _reserved: 0,
    }
}

#[test]
fn readiness_leaves_this_host_only_for_a_hunter_elsewhere_from_its_gatherers_node() {
    let mut g = gate();
    assert!(g.ready_from_here(&ready(MISSION, 4, 0, 3), 14));
    // For a hunter here, or published by a stand-in: not ours to send, and not refused.
    assert!(!g.ready_from_here(&ready(MISSION, 4, 0, 1), 14));
    assert!(!g.ready_from_here(&ready(MISSION, 5, 1, 3), 45));
    assert_eq!(g.refused, 0);
    // From another node, or naming another gatherer than its sender.
    assert!(!g.ready_from_here(&ready(MISSION, 4, 0, 3), 99));
    assert!(!g.ready_from_here(&ready(MISSION, 4, 1, 3), 14));
    assert_eq!(g.refused, 2);
}

#[test]
fn readiness_from_elsewhere_goes_to_its_hunter_here_or_on_or_nowhere() {
    let mut g = gate();
    assert_eq!(g.ready_route(&ready(MISSION, 5, 1, 0)), ReadyRoute::Here(5));
    assert_eq!(g.ready_route(&ready(MISSION, 5, 1, 3)), ReadyRoute::Relay);
    // This host's own gatherer's, back again: dropped, not refused.
    assert_eq!(g.ready_route(&ready(MISSION, 4, 0, 3)), ReadyRoute::Drop);
    assert_eq!(g.refused, 0);
    assert_eq!(
        g.ready_route(&ready(MISSION ^ 1, 5, 1, 0)),
        ReadyRoute::Drop
    );
    assert_eq!(g.ready_route(&ready(MISSION, 4, 1, 0)), ReadyRoute::Drop);
    assert_eq!(g.ready_route(&ready(MISSION, 5, 1, 9)), ReadyRoute::Drop);
    assert_eq!(g.refused, 3);
}

fn request(mission: u64, sender: u32, hunter: u32) -> RequestWire {
    RequestWire {
        header: Header::new(mission, 1, sender, hunter_to_gatherer::kind::REQUEST),
        hunter,
        ..Default::default()
    }
}

#[test]
fn requests_speak_for_their_own_hunter_both_ways() {
    let mut g = gate();
    assert!(g.request_from_here(&request(MISSION, 0, 0), 10));
    assert!(!g.request_from_here(&request(MISSION, 0, 0), 11));
    assert!(!g.request_from_here(&request(MISSION, 0, 1), 10));
    assert!(!g.request_from_here(&request(MISSION, 3, 3), 43));
    assert_eq!(g.refused, 3);
    // From hunter 3 elsewhere to gatherer 0 here (slot 4).
    assert_eq!(
        g.request_from_away((0, 3), &request(MISSION, 3, 3)),
        Some((4, 3))
    );
    // On another hunter's key, for a gatherer elsewhere, from a hunter here, of another mission.
    assert_eq!(g.request_from_away((0, 2), &request(MISSION, 3, 3)), None);
    assert_eq!(g.request_from_away((1, 3), &request(MISSION, 3, 3)), None);
    assert_eq!(g.request_from_away((0, 0), &request(MISSION, 0, 0)), None);
    assert_eq!(g.request_from_away((0, 3), &request(7, 3, 3)), None);
    assert_eq!(g.refused, 7);
}

#[test]
fn a_response_is_the_asked_gatherers_answer_to_the_asking_hunter() {
    let mut g = gate();
    let w = |sender, hunter| ResponseWire {
        header: Header::new(MISSION, 1, sender, gatherer_to_hunter::kind::RESPONSE),
        hunter,
        ..Default::default()
    };
    assert!(g.response_fits(&w(5, 0), 5, 0));
    assert!(!g.response_fits(&w(4, 0), 5, 0));
    assert!(!g.response_fits(&w(5, 1), 5, 0));
    assert_eq!(g.refused, 2);
}

#[test]
fn a_join_binds_its_slot_unless_a_live_node_holds_it() {
    let mut g = gate();
    let m = |slot, k| ToWorld::new(Header::new(MISSION, 0, slot, k));
    let dead = |_| false;
    let alive = |_| true;
    assert!(g.keep_local(m(1, kind::JOIN), 21, alive).is_some());
    assert_eq!(g.nodes[1], 21);
    assert!(g.keep_local(m(1, kind::STEP), 21, alive).is_some());
    // Another node: not while the first lives; at once once it is dead.
    assert!(g.keep_local(m(1, kind::JOIN), 22, alive).is_none());
    assert!(g.keep_local(m(1, kind::STEP), 22, dead).is_none());
    assert!(g.keep_local(m(1, kind::JOIN), 22, dead).is_some());
    assert_eq!(g.nodes[1], 22);
    // A slot elsewhere, another mission.
    assert!(g.keep_local(m(3, kind::JOIN), 23, dead).is_none());
    let mut other = m(1, kind::STEP);
    other.header.mission ^= 1;
    assert!(g.keep_local(other, 22, dead).is_none());
    assert_eq!(g.refused, 4);
}

#[test]
fn world_frames_and_the_nodes_of_observations() {
    let mut g = gate();
    assert!(g.world_frame(&Header::new(MISSION, 1, WORLD, 0)));
    assert!(!g.world_frame(&Header::new(MISSION, 1, 0, 0)));
    assert!(!g.world_frame(&Header::new(MISSION + 1, 1, WORLD, 0)));
    assert_eq!(g.refused, 2);
    let obs = |agent, node| ObservationWire {
        agent,
        node: convert::node_to_wire(node),
        ..Default::default()
    };
    // On the world's host: what the world says each slot joined from.
    let mut seen: Vec<ObservationWire> = (0..6).map(|s| obs(s, 100 + u128::from(s))).collect();
    seen[2].agent = 9;
    g.note_nodes(&seen);
    assert_eq!(g.nodes[..4], [100, 101, 0, 103]);
    // Elsewhere: this host's nodes, a stand-in's for the slots it stands in for.
    g.rewrite_nodes(&mut seen);
    let nodes: Vec<u128> = seen
        .iter()
        .map(|w| convert::node_from_wire(w.node))
        .collect();
    assert_eq!(nodes, [100, 101, 0, 43, 104, 45]);
}

/// One entry of gatherer `from`'s message to `to`, sent by slot `sender`.
fn peer(mission: u64, sender: u32, from: u32, to: u32) -> PeerWire {
    PeerWire {
        header: Header::new(mission, 1, sender, gatherer_to_gatherer::kind::PEER),
        from,
        to,
        entries: 1,
        ..Default::default()
    }
}

/// Four hunters and three gatherers (slots 4-6), gatherer 0 here (node 14), gatherers 1 and 2
/// elsewhere (stand-ins 45 and 46).
fn three_gatherers() -> Gate {
    let text = "[agents]\ngatherers = 3\n";
    let params = hgmp_config::parse_mission(text, std::path::Path::new("."), &[])
        .unwrap()
        .params;
    let away = [AgentId::gatherer(1), AgentId::gatherer(2)];
    let here = params.agents().iter().map(|a| !away.contains(a)).collect();
    let mut g = Gate::new(MISSION, params, here);
    g.stand_in(5, 45);
    g.stand_in(6, 46);
    g.nodes[4] = 14;
    g
}

#[test]
fn peer_messages_leave_this_host_only_for_gatherers_elsewhere_from_their_senders_node() {
    let mut g = three_gatherers();
    assert!(g.peer_from_here(&[peer(MISSION, 4, 0, 1)], 14));
    assert!(g.peer_from_here(&[peer(MISSION, 4, 0, 2), peer(MISSION, 4, 0, 1)], 14));
    // Published by a stand-in (it came from elsewhere), or empty: not ours, not refused here.
    assert!(!g.peer_from_here(&[peer(MISSION, 5, 1, 0)], 45));
    assert!(!g.peer_from_here(&[], 14));
    assert_eq!(g.refused, 0);
    // From another node, of another mission, naming another gatherer than its sender, a slice
    // whose items speak for two senders, and one longer than any gatherer sends.
    assert!(!g.peer_from_here(&[peer(MISSION, 4, 0, 1)], 99));
    assert!(!g.peer_from_here(&[peer(MISSION ^ 1, 4, 0, 1)], 14));
    assert!(!g.peer_from_here(&[peer(MISSION, 4, 1, 2)], 14));
    assert!(!g.peer_from_here(&[peer(MISSION, 4, 0, 1), peer(MISSION, 5, 0, 1)], 14));
    let long = vec![peer(MISSION, 4, 0, 1); MAX_PEER_ITEMS + 1];
    assert!(!g.peer_from_here(&long, 14));
    assert_eq!(g.refused, 5);
}

#[test]
fn peer_messages_from_elsewhere_go_to_the_gatherers_here_or_on_or_nowhere() {
    let mut g = three_gatherers();
    let route = |here, relay| PeerRoute { here, relay };
    assert_eq!(
        g.peer_route(&[peer(MISSION, 5, 1, 0)]),
        route(Some(5), false)
    );
    assert_eq!(g.peer_route(&[peer(MISSION, 5, 1, 2)]), route(None, true));
    let both = [peer(MISSION, 6, 2, 0), peer(MISSION, 6, 2, 1)];
    assert_eq!(g.peer_route(&both), route(Some(6), true));
    // This host's own gatherer's, back again: dropped, not refused.
    assert_eq!(g.peer_route(&[peer(MISSION, 4, 0, 1)]), route(None, false));
    assert_eq!(g.refused, 0);
    assert_eq!(g.peer_route(&[]), route(None, false));
    assert_eq!(
        g.peer_route(&[peer(MISSION ^ 1, 5, 1, 0)]),
        route(None, false)
    );
    assert_eq!(g.peer_route(&[peer(MISSION, 5, 2, 0)]), route(None, false));
    assert_eq!(g.refused, 3);
}
