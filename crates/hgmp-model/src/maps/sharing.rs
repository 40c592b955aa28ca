//! What one host shares between the explorers it runs: made by whoever hosts the agents (the
//! in-process engine one for all of them, an agent process one for its agent) and handed to each
//! explorer at construction, so that no agent reaches for anything process-wide itself.
//!
//! Sharing changes what a mission costs, never what an explorer knows: a team map holds one copy
//! of the map for explorers that provably know the same (`team_map.rs`), and a frontier field
//! from outside the process answers only for a map with the field's digest (`frontier.rs`).

use std::sync::Arc;

use crate::ground::grid::Grid;
use crate::ground::params::{FrontierKind, Params};
use crate::maps::frontier::{MapDigest, SharedField};
use crate::maps::shortcuts::Shortcuts;
use crate::maps::sightings::Sightings;
use crate::maps::team_map::{MapHandle, TeamMaps};

/// The team maps of one host's explorers and, if there is one, a frontier field of the team's
/// map from outside the process. Clones share the same.
#[derive(Clone, Debug, Default)]
pub struct Sharing {
    teams: Arc<TeamMaps>,
    field: Option<Arc<dyn SharedField>>,
}

impl Sharing {
    /// Team maps for the explorers this is handed to, and no field.
    pub fn new() -> Self {
        Sharing::default()
    }

    /// Explorers ask `field` first (see [`SharedField`]).
    pub fn with_field(mut self, field: Arc<dyn SharedField>) -> Self {
        self.field = Some(field);
        self
    }

    /// One explorer's known map on `grid` under the rules of `params`: a place in the team
    /// maps, and where there is a field, the field, a digest to ask it with and sightings to keep
    /// instead of a map while it answers (`sightings.rs`); each only where it gives the
    /// explorer's own answer under those rules ([`Shortcuts`]).
    pub(crate) fn explorer_map(&self, grid: &Arc<Grid>, params: &Params) -> ExplorerMap {
        let forget = params.perpetual.then_some(params.forget_after);
        let rim = params.hunter_frontier_kind == FrontierKind::Rim;
        let known = MapHandle::new(&self.teams, grid, forget, rim);
        let field = self.field.clone().filter(|_| Shortcuts::of(params).field);
        ExplorerMap {
            known,
            digest: field.as_ref().map(|_| MapDigest::default()),
            sightings: field.as_ref().map(|_| Sightings::new(grid.len())),
            field,
        }
    }
}

/// What [`Sharing::explorer_map`] hands one explorer.
#[derive(Debug)]
pub(crate) struct ExplorerMap {
    pub known: MapHandle,
    pub field: Option<Arc<dyn SharedField>>,
    pub digest: Option<MapDigest>,
    pub sightings: Option<Sightings>,
}
