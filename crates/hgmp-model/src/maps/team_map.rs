//! Known maps shared between the explorers of one process that know the same thing.
//!
//! Every hunter keeps the team's known map (SPEC section 3) and, with no fault, every hunter's
//! copy gets the same updates: its own sensing and the others' shares are the same discs at the
//! same tick. In one process (the in-process engine) that would be N copies of one map, each
//! updated N times a tick, and N searches over it. Instead explorers that know the same map hold
//! one [`Group`]: each records what it sensed and was shared as a batch of [`Seen`] updates, and
//! the first to need the map applies its batch to the group's map; the others find their batch
//! equal to the one applied (the same updates in the same order, which gives the same map) and
//! move on without applying it again. An explorer whose batch differs (a fresh agent, one that
//! missed a tick) leaves the group with a copy of its own map: the group's map rolled back to the
//! explorer's version (the group keeps an undo record of every update an older member has not
//! caught up with) plus its batch. So an explorer's map is always exactly what it would be with
//! a copy of its own; sharing changes only the cost. The group also caches the frontier field
//! of its map (`frontier.rs`) and one set of search buffers.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, Weak};

use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::Role;
use crate::maps::frontier::FrontierField;
use crate::maps::known_map::Discs;
use crate::maps::known_map::{KnownMap, Undo};
use crate::maps::search::Searcher;

/// One update of a known map: the disc of `role` around `centre`, seen at `tick`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Seen {
    pub tick: u32,
    pub role: Role,
    pub centre: Tile,
}

/// The step from one version of a group's map to the next.
#[derive(Debug, Default)]
struct Transition {
    batch: Vec<Seen>,
    /// The stamps the batch overwrote.
    undo: Undo,
}

/// What the frontier field costs to build, in tiles a plain search reaches, per tile of the
/// grid (a pass over every tile for the frontiers, then a search over the known ones).
const FIELD_COST: usize = 2;

/// The frontier field of a group's map and what it took to decide to build it.
#[derive(Debug, Default)]
pub(crate) struct FrontierCache {
    key: Option<(u64, u32)>,
    /// Plain searches at `key` and the tiles they reached.
    searches: usize,
    work: usize,
    built: bool,
    field: FrontierField,
}

impl FrontierCache {
    /// The field for the map at `(version, tick)`, if it is worth building: when the searches
    /// still to come (about one per member that has not searched yet), at the cost of those
    /// done, would reach more tiles than the field costs.
    pub fn field(
        &mut self,
        version: u64,
        members: usize,
        grid: &Grid,
        known: &KnownMap,
        tick: u32,
    ) -> Option<&FrontierField> {
        if self.key != Some((version, tick)) {
            self.key = Some((version, tick));
            self.built = false;
            self.searches = 0;
            self.work = 0;
        }
        if !self.built
            && self.searches > 0
            && members.saturating_sub(self.searches) * (self.work / self.searches)
                > FIELD_COST * grid.len()
        {
            self.field.compute(grid, known, tick);
            self.built = true;
        }
        self.built.then_some(&self.field)
    }

    /// A plain search on the current map reached `tiles` tiles.
    pub fn add_work(&mut self, tiles: usize) {
        self.searches += 1;
        self.work += tiles;
    }
}

/// A known map and the explorers that share it.
#[derive(Debug)]
pub(crate) struct Group {
    grid: Arc<Grid>,
    pub map: KnownMap,
    pub version: u64,
    /// `log[i]` leads from version `version - log.len() + i` to the next.
    log: VecDeque<Transition>,
    /// How many members are at each version, ascending (a handful of versions at most).
    members: Vec<(u64, usize)>,
    /// Transitions no longer needed, kept for their buffers.
    spare: Vec<Transition>,
    pub frontier: FrontierCache,
    /// Search scratch for the members, who search one at a time: one set of buffers touched.
    pub searcher: Searcher,
}

impl Group {
    fn new(grid: Arc<Grid>, map: KnownMap) -> Self {
        let map_len = grid.len();
        Group {
            grid,
            map,
            version: 0,
            log: VecDeque::new(),
            members: vec![(0, 1)],
            spare: Vec::new(),
            frontier: FrontierCache::default(),
            searcher: Searcher::new(map_len),
        }
    }

    /// How many explorers share this group.
    pub fn members(&self) -> usize {
        self.members.iter().map(|m| m.1).sum()
    }

    fn oldest_logged(&self) -> u64 {
        self.version - self.log.len() as u64
    }

    fn leave(&mut self, version: u64) {
        if let Some(i) = self.members.iter().position(|m| m.0 == version) {
            self.members[i].1 -= 1;
            if self.members[i].1 == 0 {
                self.members.remove(i);
            }
        }
        self.trim();
    }

    fn join(&mut self, version: u64) {
        match self.members.iter().position(|m| m.0 >= version) {
            Some(i) if self.members[i].0 == version => self.members[i].1 += 1,
            Some(i) => self.members.insert(i, (version, 1)),
            None => self.members.push((version, 1)),
        }
    }

    /// Forget the transitions no member needs any more.
    fn trim(&mut self) {
        let oldest = self.members.first().map_or(self.version, |m| m.0);
        while !self.log.is_empty() && self.oldest_logged() < oldest {
            let t = self.log.pop_front().expect("not empty");
            self.spare.push(t);
        }
    }
}

/// Apply `batch` to `map` (discs, and rings where frontiers are rim tiles), recording what it
/// overwrites in `undo` if given.
fn apply(map: &mut KnownMap, grid: &Grid, discs: &Discs, batch: &[Seen], undo: Option<&mut Undo>) {
    match undo {
        Some(undo) => {
            for s in batch {
                map.see_disc_undoable(grid, discs.of(s.role), s.centre, s.tick, undo);
                if let Some(rim) = discs.rim(s.role) {
                    map.mark_rim_undoable(grid, rim, s.centre, s.tick, undo);
                }
            }
        }
        None => {
            for s in batch {
                map.see_disc(grid, discs.of(s.role), s.centre, s.tick);
                if let Some(rim) = discs.rim(s.role) {
                    map.mark_rim(grid, rim, s.centre, s.tick);
                }
            }
        }
    }
}

fn lock(group: &Mutex<Group>) -> MutexGuard<'_, Group> {
    // A panic while the lock was held leaves no half-applied batch behind that a later flush
    // would trust: the batch is logged only after it was applied.
    group.lock().unwrap_or_else(|e| e.into_inner())
}

/// The groups whose map is still empty, which explorers created now join. Held by the
/// [`Sharing`](crate::maps::sharing::Sharing) a host hands its explorers.
#[derive(Debug, Default)]
pub struct TeamMaps {
    fresh: Mutex<Vec<Weak<Mutex<Group>>>>,
}

/// One explorer's known map: a version of its group's map plus the updates since.
#[derive(Debug)]
pub(crate) struct MapHandle {
    group: Arc<Mutex<Group>>,
    version: u64,
    pending: Vec<Seen>,
}

impl MapHandle {
    /// An empty map on `grid` (forgetting after `forget` ticks, keeping rim marks if `rim`),
    /// shared with the other explorers of `teams` whose map is still the same empty one.
    pub fn new(teams: &TeamMaps, grid: &Arc<Grid>, forget: Option<u32>, rim: bool) -> Self {
        let mut fresh = teams.fresh.lock().unwrap_or_else(|e| e.into_inner());
        fresh.retain(|w| w.strong_count() > 0);
        for w in fresh.iter() {
            let Some(group) = w.upgrade() else { continue };
            let mut g = lock(&group);
            if g.version == 0
                && Arc::ptr_eq(&g.grid, grid)
                && g.map.forget_after() == forget
                && g.map.has_rim() == rim
            {
                g.join(0);
                drop(g);
                return MapHandle {
                    group,
                    version: 0,
                    pending: Vec::new(),
                };
            }
        }
        let map = if rim {
            KnownMap::with_rim(grid.len(), forget)
        } else {
            KnownMap::new(grid.len(), forget)
        };
        let group = Arc::new(Mutex::new(Group::new(grid.clone(), map)));
        fresh.push(Arc::downgrade(&group));
        MapHandle {
            group,
            version: 0,
            pending: Vec::new(),
        }
    }

    pub fn push(&mut self, seen: Seen) {
        self.pending.push(seen);
    }

    /// Apply the updates pending, if any (an explorer whose batch is empty may stay behind
    /// for now: its map is the same whenever it catches up). Takes no lock when none is.
    pub fn flush_pending(&mut self, discs: &Discs) {
        if !self.pending.is_empty() {
            self.flush(discs);
        }
    }

    /// Apply the pending updates; afterwards the group's map is this explorer's map.
    pub fn flush(&mut self, discs: &Discs) {
        let mut g = lock(&self.group);
        if self.pending.is_empty() && self.version == g.version {
            return;
        }
        let v = self.version;
        if v == g.version {
            // The first of the group to need this version: apply the batch, and keep it (with
            // its undo record) for the members still behind, if any.
            if g.members() > 1 {
                let mut t = g.spare.pop().unwrap_or_default();
                t.undo.clear();
                let Group { map, grid, .. } = &mut *g;
                apply(map, grid, discs, &self.pending, Some(&mut t.undo));
                t.batch.clear();
                std::mem::swap(&mut t.batch, &mut self.pending);
                g.log.push_back(t);
            } else {
                let Group { map, grid, .. } = &mut *g;
                apply(map, grid, discs, &self.pending, None);
                self.pending.clear();
            }
            g.version += 1;
            g.leave(v);
            g.join(v + 1);
            self.version = v + 1;
            return;
        }
        let caught_up = v + 1 == g.version
            && g.log
                .get((v - g.oldest_logged()) as usize)
                .is_some_and(|t| t.batch == self.pending);
        if caught_up {
            g.leave(v);
            g.join(v + 1);
            self.version = v + 1;
            self.pending.clear();
            return;
        }
        // Diverged (or behind by more than one batch): a map of its own.
        let grid = g.grid.clone();
        let mut map = g.map.clone();
        let skip = (v - g.oldest_logged()) as usize;
        for t in g.log.iter().skip(skip).rev() {
            let updates = t
                .batch
                .iter()
                .map(|s| (discs.of(s.role), discs.rim(s.role), s.centre));
            map.undo(&grid, updates, &t.undo);
        }
        g.leave(v);
        drop(g);
        apply(&mut map, &grid, discs, &self.pending, None);
        self.pending.clear();
        self.group = Arc::new(Mutex::new(Group::new(grid, map)));
        self.version = 0;
    }

    /// The group, whose map is this explorer's once [`MapHandle::flush`]ed.
    pub fn group(&self) -> MutexGuard<'_, Group> {
        let g = lock(&self.group);
        debug_assert!(self.pending.is_empty() && g.version == self.version);
        g
    }
}

impl Clone for MapHandle {
    fn clone(&self) -> Self {
        lock(&self.group).join(self.version);
        MapHandle {
            group: self.group.clone(),
            version: self.version,
            pending: self.pending.clone(),
        }
    }
}

impl Drop for MapHandle {
    fn drop(&mut self) {
        lock(&self.group).leave(self.version);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::grid::Connectivity;
    use crate::ground::params::Params;
    use proptest::prelude::*;

    proptest! {
        /// Handles that share, lag, diverge, are cloned and dropped always hold exactly the map
        /// a private copy with the same updates would.
        #[test]
        fn shared_maps_equal_private_copies(
            ticks in proptest::collection::vec(
                (
                    proptest::collection::vec((0u32..64, 0u8..3), 1..6),
                    proptest::collection::vec(0u8..8, 5),
                ),
                1..30,
            ),
            rim in any::<bool>(),
        ) {
            let grid = Arc::new(Grid::open(8, 8, Connectivity::Four));
            let mut params = Params::paper();
            params.gatherer_sensing_radius = 2.0;
            if rim {
                params.hunter_frontier_kind = crate::ground::params::FrontierKind::Rim;
            }
            let discs = Discs::new(&params);
            let teams = TeamMaps::default();
            let roles = [Role::Hunter, Role::Gatherer, Role::Generalist];
            let fresh = || if rim { KnownMap::with_rim(64, Some(4)) } else { KnownMap::new(64, Some(4)) };
            let mut handles: Vec<(MapHandle, KnownMap)> = (0..5)
                .map(|_| (MapHandle::new(&teams, &grid, Some(4), rim), fresh()))
                .collect();
            for (tick, (updates, fate)) in ticks.iter().enumerate() {
                let tick = tick as u32;
                for (i, (h, reference)) in handles.iter_mut().enumerate() {
                    let what = fate[i % fate.len()];
                    if what == 0 {
                        continue; // not called this tick
                    }
                    for (k, &(centre, role)) in updates.iter().enumerate() {
                        if what == 1 && k == 0 {
                            continue; // missed one update
                        }
                        let seen = Seen { tick, role: roles[role as usize], centre };
                        h.push(seen);
                        reference.see_disc(&grid, discs.of(seen.role), centre, tick);
                        if let Some(r) = discs.rim(seen.role) {
                            reference.mark_rim(&grid, r, centre, tick);
                        }
                    }
                    if what != 2 {
                        h.flush(&discs);
                        prop_assert_eq!(&h.group().map, &*reference);
                    } else if fate[(i + 1) % fate.len()] == 0 {
                        h.flush_pending(&discs);
                    }
                }
                match fate[0] {
                    6 => {
                        let copy = (handles[1].0.clone(), handles[1].1.clone());
                        handles.push(copy);
                    }
                    7 if handles.len() > 2 => {
                        handles.remove(2);
                    }
                    _ => {}
                }
            }
            for (h, reference) in handles.iter_mut() {
                h.flush(&discs);
                prop_assert_eq!(&h.group().map, &*reference);
            }
        }
    }
}
