//! Which of the speed-ups an explorer may be handed give it the answer its own search would,
//! under a mission's frontier rules: the one rule, asked by the host's sharing
//! (`sharing.rs`), the multi-process world (`frontier::publishes_field`) and the memory
//! estimate.

use crate::ground::params::{FrontierKind, FrontierSearch, Params};

/// The shortcuts that hold for a mission.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shortcuts {
    /// A frontier field (the world's shared one, a team map's cached one, and the sightings an
    /// explorer keeps while a shared one answers): it holds the nearest edge frontier by path,
    /// ties lowest tile index, which is the answer only of `frontier_search = "path"` with
    /// `frontier_kind = "edge"`.
    pub field: bool,
    /// One known map for the explorers of a process that know the same: its undo record keeps
    /// the last-seen stamps, not rim marks, so with rim frontiers each explorer keeps its own.
    pub team_maps: bool,
}

impl Shortcuts {
    pub fn of(p: &Params) -> Self {
        let edge = p.hunter_frontier_kind == FrontierKind::Edge;
        Shortcuts {
            field: edge && p.hunter_frontier_search == FrontierSearch::Path,
            team_maps: edge,
        }
    }
}
