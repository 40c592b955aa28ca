//! Agent slots: the position of each agent in sender order (hunters, then gatherers; or
//! generalists), which is also its index in the `obs` slice and its `ev/<slot>` service.

use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::{Params, Scheme};

/// Every agent of the mission, in slot order.
pub fn agents(p: &Params) -> Vec<AgentId> {
    match p.scheme {
        Scheme::HunterGatherer => (0..p.hunters)
            .map(AgentId::hunter)
            .chain((0..p.gatherers).map(AgentId::gatherer))
            .collect(),
        Scheme::SingleType => (0..p.generalists).map(AgentId::generalist).collect(),
    }
}

/// The slot of an agent, if it belongs to the mission.
pub fn slot(p: &Params, id: AgentId) -> Option<u32> {
    match (p.scheme, id.role) {
        (Scheme::HunterGatherer, Role::Hunter) if id.index < p.hunters => Some(id.index),
        (Scheme::HunterGatherer, Role::Gatherer) if id.index < p.gatherers => {
            Some(p.hunters + id.index)
        }
        (Scheme::SingleType, Role::Generalist) if id.index < p.generalists => Some(id.index),
        _ => None,
    }
}
