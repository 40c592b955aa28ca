//! The names of things: a task's id, an agent's role and an agent's id, whose order is the
//! "sender order" every batch of messages is handled in. Plain values; nothing here knows what
//! the things do.

use serde::{Deserialize, Serialize};

/// A task's identity: unique for the whole mission (a respawned task gets a new id).
pub type TaskId = u32;

/// An agent's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Hunter,
    Gatherer,
    Generalist,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Hunter => "hunter",
            Role::Gatherer => "gatherer",
            Role::Generalist => "generalist",
        }
    }

    /// The role of [`Role::name`].
    pub fn from_name(name: &str) -> Option<Role> {
        [Role::Hunter, Role::Gatherer, Role::Generalist]
            .into_iter()
            .find(|r| r.name() == name)
    }
}

/// An agent: its role and its index within the role. Ordered by role, then index: this is the
/// "sender id order" in which every batch of messages is handled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct AgentId {
    pub role: Role,
    pub index: u32,
}

impl AgentId {
    pub fn hunter(index: u32) -> Self {
        AgentId {
            role: Role::Hunter,
            index,
        }
    }
    pub fn gatherer(index: u32) -> Self {
        AgentId {
            role: Role::Gatherer,
            index,
        }
    }
    pub fn generalist(index: u32) -> Self {
        AgentId {
            role: Role::Generalist,
            index,
        }
    }
}

impl AgentId {
    /// `role:index` (`gatherer:1`), as `Display` writes it.
    pub fn parse(text: &str) -> Option<AgentId> {
        let (role, index) = text.split_once(':')?;
        Some(AgentId {
            role: Role::from_name(role)?,
            index: index.parse().ok()?,
        })
    }
}

impl std::fmt::Display for AgentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.role.name(), self.index)
    }
}
