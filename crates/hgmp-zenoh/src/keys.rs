//! The Zenoh key expressions of a mission: everything under `hgmp/<mission>/` (mission names
//! are `[A-Za-z0-9_-]`, which key expressions take as they are).

pub struct Keys {
    base: String,
}

impl Keys {
    pub fn new(mission: &str) -> Self {
        Keys {
            base: format!("hgmp/{mission}"),
        }
    }

    /// The world's host -> the other hosts: phases, observations, board, readiness.
    pub fn down(&self) -> String {
        format!("{}/down", self.base)
    }

    /// The other hosts -> the world's host: agents' messages to the world, readiness.
    pub fn up(&self) -> String {
        format!("{}/up", self.base)
    }

    /// Gatherer `j`'s queryable: a hunter's request in, the gatherer's response out.
    pub fn gatherer(&self, j: u32) -> String {
        format!("{}/gatherer/{j}", self.base)
    }

    /// The world's host's queryable: the mission file.
    pub fn mission(&self) -> String {
        format!("{}/mission", self.base)
    }

    /// Liveliness token of a bridge (`world`, `host/<zid>`).
    pub fn alive(&self, who: &str) -> String {
        format!("{}/alive/{who}", self.base)
    }

    /// Liveliness token of the agent of `slot`, held by its host's bridge `zid`.
    pub fn agent_alive(&self, slot: usize, zid: &str) -> String {
        format!("{}/alive/agent/{slot}/{zid}", self.base)
    }

    /// Every agent's liveliness token.
    pub fn agents_alive(&self) -> String {
        format!("{}/alive/agent/**", self.base)
    }

    /// The slot of an agent's liveliness token `key`, if it is one.
    pub fn agent_slot(&self, key: &str) -> Option<usize> {
        let rest = key.strip_prefix(&format!("{}/alive/agent/", self.base))?;
        let (slot, zid) = rest.split_once('/')?;
        if zid.is_empty() || zid.contains('/') {
            return None;
        }
        slot.parse().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_agent_token_names_its_slot_and_nothing_else_does() {
        let k = Keys::new("m1");
        assert_eq!(k.agent_slot(&k.agent_alive(3, "abc")), Some(3));
        assert_eq!(k.agent_slot(&k.alive("world")), None);
        assert_eq!(k.agent_slot("hgmp/m2/alive/agent/3/abc"), None);
        assert_eq!(k.agent_slot("hgmp/m1/alive/agent/x/abc"), None);
        assert_eq!(k.agent_slot("hgmp/m1/alive/agent/3"), None);
        assert_eq!(k.agent_slot("hgmp/m1/alive/agent/3/a/b"), None);
    }
}
