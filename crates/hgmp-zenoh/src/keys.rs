//! The Zenoh key expressions of a mission: everything under `hgmp/<mission>/` (mission names
//! are `[A-Za-z0-9_-]`, which key expressions take as they are), and what a key that comes in
//! names (a slot, a gatherer, whose liveliness token it is).

#[derive(Clone, Debug)]
pub(crate) struct Keys {
    base: String,
}

/// Whose liveliness token a key is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Token {
    /// The world's host's bridge (`alive/world`).
    World,
    /// A bridge of another host (`alive/host/<zid>`).
    Host,
    /// The agent of a slot, held by its host's bridge (`alive/agent/<slot>/<zid>`).
    Agent(usize),
    /// None of the mission's tokens.
    Stray,
}

impl Keys {
    pub(crate) fn new(mission: &str) -> Self {
        Keys {
            base: format!("hgmp/{mission}"),
        }
    }

    /// The world's host -> the other hosts: phases, observations, board, readiness.
    pub(crate) fn down(&self) -> String {
        format!("{}/down", self.base)
    }

    /// Another host -> the world's host: what the agent of `slot` says (its messages to the
    /// world, a gatherer's readiness). One key per slot, so that Zenoh's access control can
    /// let a host's certificate put only on its own agents' keys (docs/multi-host.md).
    pub(crate) fn up(&self, slot: usize) -> String {
        format!("{}/up/{slot}", self.base)
    }

    /// Every slot's `up` key.
    pub(crate) fn ups(&self) -> String {
        format!("{}/up/*", self.base)
    }

    /// The slot of an `up` key.
    pub(crate) fn up_slot(&self, key: &str) -> Option<usize> {
        number(key.strip_prefix(&format!("{}/up/", self.base))?)
    }

    /// Gatherer `j`'s queryable (every hunter's requests): `gatherer/<j>/<hunter's slot>`.
    pub(crate) fn gatherer(&self, j: u32) -> String {
        format!("{}/gatherer/{j}/*", self.base)
    }

    /// Where the hunter of `slot` sends its requests to gatherer `j`.
    pub(crate) fn request(&self, j: u32, slot: usize) -> String {
        format!("{}/gatherer/{j}/{slot}", self.base)
    }

    /// The gatherer and the hunter's slot of a request's key.
    pub(crate) fn request_of(&self, key: &str) -> Option<(u32, usize)> {
        let rest = key.strip_prefix(&format!("{}/gatherer/", self.base))?;
        let (j, slot) = rest.split_once('/')?;
        Some((j.parse().ok()?, number(slot)?))
    }

    /// The world's live feed, for watchers on other hosts.
    pub(crate) fn live(&self) -> String {
        format!("{}/live", self.base)
    }

    /// The world's host's queryable: the mission file.
    pub(crate) fn mission(&self) -> String {
        format!("{}/mission", self.base)
    }

    /// Liveliness token of a bridge (`world`, `host/<zid>`).
    pub(crate) fn alive(&self, who: &str) -> String {
        format!("{}/alive/{who}", self.base)
    }

    /// Liveliness token of the agent of `slot`, held by its host's bridge `zid`.
    pub(crate) fn agent_alive(&self, slot: usize, zid: &str) -> String {
        format!("{}/alive/agent/{slot}/{zid}", self.base)
    }

    /// Every agent's liveliness token.
    pub(crate) fn agents_alive(&self) -> String {
        format!("{}/alive/agent/**", self.base)
    }

    /// Whose liveliness token `key` is.
    pub(crate) fn token(&self, key: &str) -> Token {
        if let Some(slot) = self.agent_slot(key) {
            return Token::Agent(slot);
        }
        match key.strip_prefix(&self.alive("")) {
            Some("world") => Token::World,
            Some(zid) if zid.strip_prefix("host/").is_some_and(|z| !z.is_empty()) => Token::Host,
            _ => Token::Stray,
        }
    }

    /// The slot of an agent's liveliness token `key`, if it is one.
    pub(crate) fn agent_slot(&self, key: &str) -> Option<usize> {
        let rest = key.strip_prefix(&format!("{}/alive/agent/", self.base))?;
        let (slot, zid) = rest.split_once('/')?;
        if zid.is_empty() || zid.contains('/') {
            return None;
        }
        number(slot)
    }
}

/// A decimal number, digits only (no sign, no slash).
fn number(text: &str) -> Option<usize> {
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    text.parse().ok()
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
        assert_eq!(k.agent_slot("hgmp/m1/alive/agent/+3/abc"), None);
    }

    #[test]
    fn tokens_are_told_apart_by_their_keys() {
        let k = Keys::new("m1");
        assert_eq!(k.token(&k.alive("world")), Token::World);
        assert_eq!(k.token(&k.alive("host/7f3a")), Token::Host);
        assert_eq!(k.token(&k.agent_alive(4, "7f3a")), Token::Agent(4));
        assert_eq!(k.token(&k.alive("host/")), Token::Stray);
        assert_eq!(k.token("hgmp/m2/alive/world"), Token::Stray);
        assert_eq!(k.token("hgmp/m1/alive/agent/x/7f3a"), Token::Stray);
        assert_eq!(k.token("hgmp/m1/alive/worlds"), Token::Stray);
    }

    #[test]
    fn up_and_request_keys_name_their_slot() {
        let k = Keys::new("m1");
        assert_eq!(k.up_slot(&k.up(5)), Some(5));
        assert_eq!(k.up_slot("hgmp/m1/up/5/x"), None);
        assert_eq!(k.up_slot("hgmp/m1/up/"), None);
        assert_eq!(k.up_slot("hgmp/m2/up/5"), None);
        assert_eq!(k.request_of(&k.request(1, 3)), Some((1, 3)));
        assert_eq!(k.request_of("hgmp/m1/gatherer/1"), None);
        assert_eq!(k.request_of("hgmp/m1/gatherer/1/3/4"), None);
    }
}
