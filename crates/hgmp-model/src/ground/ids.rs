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

    /// `gatherer:1,hunter:3`: agents as `role:index`, comma-separated, each once (in the
    /// order first named); the error names the part that is not an agent.
    pub fn parse_list(text: &str) -> Result<Vec<AgentId>, String> {
        let mut out = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let id = AgentId::parse(part)
                .ok_or_else(|| format!("`{part}`: expected role:index, as gatherer:1"))?;
            if !out.contains(&id) {
                out.push(id);
            }
        }
        Ok(out)
    }
}

impl std::fmt::Display for AgentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.role.name(), self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_of_agents_parses_once_each_or_names_the_bad_part() {
        let v = AgentId::parse_list(" gatherer:1, hunter:3,,gatherer:1").unwrap();
        assert_eq!(v, vec![AgentId::gatherer(1), AgentId::hunter(3)]);
        assert!(AgentId::parse_list("").unwrap().is_empty());
        let e = AgentId::parse_list("hunter:0,hunter").unwrap_err();
        assert!(e.contains("`hunter`"), "{e}");
        assert!(AgentId::parse_list("pilot:1").is_err());
    }
}
