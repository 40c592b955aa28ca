//! The world's copy of the team's known map, from the board's shares, and the frontier field it
//! publishes of it every tick (`hgmp_shm::FieldWriter`).

use crate::error::IpcError;
use hgmp_model::explore::Discs;
use hgmp_model::frontier::{FrontierField, MapDigest};
use hgmp_model::grid::Grid;
use hgmp_model::known_map::KnownMap;
use hgmp_model::messages::MapShare;
use hgmp_model::world::World;
use hgmp_shm::{FieldWriter, MissionEnv};
use std::sync::Arc;

/// The map every explorer that got every share of every tick since the start knows.
pub(crate) struct TeamField {
    writer: FieldWriter,
    grid: Arc<Grid>,
    discs: Arc<Discs>,
    map: KnownMap,
    digest: MapDigest,
    field: FrontierField,
}

impl TeamField {
    /// A field for `world`'s mission, if it is one that gains from it
    /// (`hgmp_model::frontier::publishes_field`).
    pub(crate) fn create(env: &MissionEnv, world: &World) -> Result<Option<Self>, IpcError> {
        let p = world.params();
        if !hgmp_model::frontier::publishes_field(p) {
            return Ok(None);
        }
        let grid = world.grid().clone();
        Ok(Some(TeamField {
            writer: FieldWriter::create(env, grid.len())?,
            map: KnownMap::new(grid.len(), p.perpetual.then_some(p.forget_after)),
            grid,
            discs: world.discs().clone(),
            digest: MapDigest::default(),
            field: FrontierField::default(),
        }))
    }

    /// Phase 3 of `tick`: the board's shares join the map (as an explorer takes them,
    /// `Explorer::handle_share`), and the field of the map is published.
    pub(crate) fn publish(&mut self, tick: u32, shares: &[MapShare]) {
        for s in shares.iter().filter(|s| self.grid.contains(s.tile)) {
            let role = s.from.role;
            self.map
                .see_disc(&self.grid, self.discs.of(role), s.tile, tick);
            self.digest.add(tick, role, s.tile);
        }
        if self.map.none_unknown_at(tick) {
            // No frontier anywhere: explorers find that out at once on their own maps (the
            // same as this one), without a field.
            return;
        }
        self.field.compute(&self.grid, &self.map, tick);
        if self.field.frontiers() == 0 {
            self.map.note_all_seen();
        }
        self.writer.publish(tick, self.digest, &self.field);
    }
}
