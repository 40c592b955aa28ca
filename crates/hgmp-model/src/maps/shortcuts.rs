//! Which of the speed-ups an explorer may be handed give it the answer its own search would,
//! under a mission's frontier rules: the one rule, asked by the host's sharing (`sharing.rs`),
//! the multi-process world (`frontier::publishes_field`) and the explorer itself.

use crate::ground::params::{FrontierKind, FrontierSearch, Params};

/// The shortcuts that hold for a mission.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shortcuts {
    /// A frontier field (the world's shared one, a team map's cached one, and the sightings an
    /// explorer keeps while a shared one answers): it holds the nearest edge frontier by path,
    /// ties lowest tile index, which is the answer only of `frontier_search = "path"` with
    /// `frontier_kind = "edge"`. (Team maps hold for every rule: their undo record keeps the
    /// rim marks too.)
    pub field: bool,
}

impl Shortcuts {
    pub fn of(p: &Params) -> Self {
        Shortcuts {
            field: p.hunter_frontier_kind == FrontierKind::Edge
                && p.hunter_frontier_search == FrontierSearch::Path,
        }
    }
}
