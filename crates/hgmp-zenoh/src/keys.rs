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

    /// Liveliness token of a bridge (`world`, or the slots of a remote host's agents).
    pub fn alive(&self, who: &str) -> String {
        format!("{}/alive/{who}", self.base)
    }
}
