//! The mission's iceoryx2 nodes: one a process, named for it (`world`, `hunter-3`; a bridge's
//! stand-ins take the names of the agents they stand in for), and which of them are alive, as
//! iceoryx2's node files say. Every look at who is alive goes through here.

use crate::env::MissionEnv;
use crate::error::ShmError;
use crate::ports::S;
use hgmp_model::messages::AgentId;
use iceoryx2::config::Config;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use std::time::Duration;

/// The name of the world's node (the world process's, or a bridge's stand-in for it).
pub const WORLD: &str = "world";

/// The name of `agent`'s node (its process's, or a bridge's stand-in's): `hunter-3`.
pub fn agent_node_name(agent: AgentId) -> String {
    format!("{}-{}", agent.role.name(), agent.index)
}

/// Create a node of this mission, named for its process.
pub fn node(env: &MissionEnv, name: &str) -> Result<Node<S>, ShmError> {
    let node = NodeBuilder::new()
        .name(&NodeName::new(name).map_err(|e| ShmError::iox("node name", e))?)
        .config(&env.config)
        .create::<S>()
        .map_err(|e| ShmError::iox(format!("creating node {name}"), e))?;
    // iceoryx2 installs its SIGINT/SIGTERM handlers on the first termination check; do it now,
    // so that a SIGTERM during start-up ends the process cleanly too.
    let _ = node.wait(Duration::ZERO);
    Ok(node)
}

/// Whether SIGINT or SIGTERM asked this process to stop.
/// (iceoryx2's `Node::wait(ZERO)` would say the same after a `nanosleep` of zero, a system
/// call and a chance for the scheduler to run someone else, at every phase of every agent.)
pub fn termination_requested(node: &Node<S>) -> bool {
    node.signal_handling_mode() == SignalHandlingMode::HandleTerminationRequests
        && iceoryx2_bb_posix::signal::SignalHandler::termination_requested()
}

/// How many nodes of `agents` are alive in the mission of `config` (observers and the world's
/// own nodes do not count). A listing reads every node's details file.
pub fn agents_alive(config: &Config, agents: &[AgentId]) -> usize {
    let mut names: Vec<String> = agents.iter().map(|a| agent_node_name(*a)).collect();
    names.sort_unstable();
    let mut alive = 0;
    let _ = Node::<S>::list(config, |state| {
        if let NodeState::Alive(v) = &state
            && NodeView::details(v).as_ref().is_some_and(|d| {
                names
                    .binary_search_by(|n| n.as_str().cmp(d.name().as_str()))
                    .is_ok()
            })
        {
            alive += 1;
        }
        CallbackProgression::Continue
    });
    alive
}

/// Whether a node named `name` is alive in the mission of `config`.
pub fn named_alive(config: &Config, name: &str) -> bool {
    let mut alive = false;
    let _ = Node::<S>::list(config, |state| {
        if let NodeState::Alive(v) = &state
            && NodeView::details(v)
                .as_ref()
                .is_some_and(|d| d.name().as_str() == name)
        {
            alive = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    alive
}

/// Whether the node `id` is alive in the mission of `config`.
pub fn node_alive(config: &Config, id: u128) -> bool {
    let mut alive = false;
    let _ = Node::<S>::list(config, |state| {
        if let NodeState::Alive(v) = &state
            && NodeView::id(v).value() == id
        {
            alive = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    alive
}

/// The pid of the process of node `id` of the mission of `config`, if its node is listed.
pub fn pid_of_node(config: &Config, id: u128) -> Option<u32> {
    let mut pid = None;
    let _ = Node::<S>::list(config, |state| {
        let (node, its_pid) = match &state {
            NodeState::Alive(v) => (NodeView::id(v).value(), details_pid(v)),
            NodeState::Dead(v) => (NodeView::id(v).value(), details_pid(v)),
            _ => return CallbackProgression::Continue,
        };
        if node == id {
            pid = its_pid;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    pid
}

/// The pid of a live process whose node is named `name` in the mission of `config`, other than
/// the node `other_than` (a process asking about its twin).
pub fn pid_of_named(config: &Config, name: &str, other_than: u128) -> Option<u32> {
    let mut pid = None;
    let _ = Node::<S>::list(config, |state| {
        if let NodeState::Alive(v) = &state
            && NodeView::id(v).value() != other_than
            && NodeView::details(v)
                .as_ref()
                .is_some_and(|d| d.name().as_str() == name)
        {
            pid = details_pid(v);
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    pid
}

/// Every listed node of the mission of `config` (alive or dead) with its process's pid, sorted
/// by node: one listing for many lookups (a listing reads every node's files).
pub fn node_pids(config: &Config) -> Vec<(u128, u32)> {
    let mut out = Vec::new();
    let _ = Node::<S>::list(config, |state| {
        let (node, pid) = match &state {
            NodeState::Alive(v) => (NodeView::id(v).value(), details_pid(v)),
            NodeState::Dead(v) => (NodeView::id(v).value(), details_pid(v)),
            _ => return CallbackProgression::Continue,
        };
        if let Some(pid) = pid {
            out.push((node, pid));
        }
        CallbackProgression::Continue
    });
    out.sort_unstable();
    out
}

fn details_pid(v: &impl NodeView) -> Option<u32> {
    let d = NodeView::details(v).as_ref()?;
    u32::try_from(d.process_id().value()).ok()
}

/// How many of a mission's nodes are alive, dead, or neither (iceoryx2 cannot tell: a node
/// half made by a process killed while making it, or one being made now).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Census {
    pub alive: usize,
    pub dead: usize,
    pub undefined: usize,
}

/// The nodes of the mission of `config`, counted by state.
pub fn census(config: &Config) -> Census {
    let mut c = Census::default();
    let _ = Node::<S>::list(config, |state| {
        match state {
            // A node this process may not look at is someone's, alive as far as we know.
            NodeState::Alive(_) | NodeState::Inaccessible(_) => c.alive += 1,
            NodeState::Dead(_) => c.dead += 1,
            NodeState::Undefined(_) => c.undefined += 1,
        }
        CallbackProgression::Continue
    });
    c
}

/// Remove the stale resources of the dead nodes of the mission of `config` (iceoryx2's
/// dead-node cleanup; the watch for stillborn files only when there is a dead node).
pub(crate) fn remove_dead(config: &Config) {
    if census(config).dead == 0 {
        return;
    }
    crate::stillborn::watch(config, || {
        let _ = Node::<S>::list(config, |state| {
            if let NodeState::Dead(view) = state {
                let _ = view.try_remove_stale_resources();
            }
            CallbackProgression::Continue
        });
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_env::env;

    #[test]
    fn live_nodes_are_counted_by_name_and_found_by_id() {
        let env = env();
        let (a, b) = (AgentId::hunter(3), AgentId::gatherer(0));
        assert_eq!(agent_node_name(a), "hunter-3");
        assert_eq!(agents_alive(&env.config, &[a, b]), 0);
        let n = node(&env, &agent_node_name(a)).unwrap();
        let w = node(&env, WORLD).unwrap();
        assert_eq!(agents_alive(&env.config, &[a, b]), 1);
        assert_eq!(agents_alive(&env.config, &[b]), 0);
        assert!(named_alive(&env.config, WORLD));
        assert!(node_alive(&env.config, n.id().value()));
        let me = Some(std::process::id());
        assert_eq!(pid_of_node(&env.config, n.id().value()), me);
        assert_eq!(pid_of_named(&env.config, "hunter-3", 0), me);
        assert_eq!(pid_of_named(&env.config, "hunter-3", n.id().value()), None);
        assert_eq!(census(&env.config).alive, 2);
        let id = w.id().value();
        drop(w);
        assert!(!named_alive(&env.config, WORLD));
        assert!(!node_alive(&env.config, id));
        drop(n);
        assert_eq!(agents_alive(&env.config, &[a, b]), 0);
    }
}
