//! Frontier exploration (Yamauchi 1997) as hunters and generalists do it: the team's known map,
//! the nearest frontier by path distance, and the steps toward it. The known map is updated from
//! the agent's own sensing and from the shares of the others. What its host shares with it (a team
//! map, a frontier field from outside the process: [`Sharing`]) is handed to it when it is made.

pub use crate::maps::known_map::Discs;

use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::AgentId;
use crate::ground::messages::MapShare;
use crate::ground::params::{Frontier, Params};
use crate::maps::frontier::{MapDigest, SharedField};
use crate::maps::known_map::KnownMap;
use crate::maps::search::{Found, Rules};
use crate::maps::sharing::{ExplorerMap, Sharing};
use crate::maps::sightings::Sightings;
use crate::maps::team_map::{Group, MapHandle, Seen};
use std::sync::Arc;

/// An exploring agent's map and frontier choice.
#[derive(Clone, Debug)]
pub struct Explorer {
    me: AgentId,
    grid: Arc<Grid>,
    discs: Arc<Discs>,
    known: MapHandle,
    /// This tick's own sensing, until its place among the shares (sender order) is known: the
    /// updates of explorers that know the same are then the same sequence (`team_map.rs`).
    own: Option<Seen>,
    frontier: Frontier,
    /// Which frontiers it weighs, and what a frontier is.
    rules: Rules,
    radius: f64,
    /// The frontier this agent headed for in its last move.
    target: Option<Tile>,
    /// Targets that lower-id agents of the same role shared this tick.
    peer_targets: Vec<Tile>,
    /// A frontier field of the team's map from outside this process, if its host has one.
    field: Option<Arc<dyn SharedField>>,
    /// Of every update of the known map since it was empty, kept only where there is a
    /// `field` to ask with it (none in one process: no work there).
    digest: Option<MapDigest>,
    /// Where there is a shared field, the map is kept as its sightings while the field answers
    /// every question (`sightings.rs`), and built from them the first time it does not; then
    /// `known` holds it from there on.
    sightings: Option<Sightings>,
}

impl Explorer {
    /// An explorer that shares nothing with others (for tests and tools; hosts use
    /// [`Explorer::hosted`]).
    pub fn new(me: AgentId, grid: Arc<Grid>, discs: Arc<Discs>, params: &Params) -> Self {
        Explorer::hosted(me, grid, discs, params, &Sharing::new())
    }

    /// An explorer that shares what its host shares between its explorers.
    pub fn hosted(
        me: AgentId,
        grid: Arc<Grid>,
        discs: Arc<Discs>,
        params: &Params,
        sharing: &Sharing,
    ) -> Self {
        let ExplorerMap {
            known,
            field,
            digest,
            sightings,
        } = sharing.explorer_map(&grid, params);
        Explorer {
            me,
            known,
            own: None,
            grid,
            discs,
            frontier: params.hunter_frontier,
            rules: Rules {
                search: params.hunter_frontier_search,
                kind: params.hunter_frontier_kind,
            },
            radius: params.hunter_sensing_radius,
            target: None,
            peer_targets: Vec::new(),
            field,
            digest,
            sightings,
        }
    }

    /// A copy of this agent's known map (for tests and observers; an explorer that kept its
    /// sightings keeps its map from then on).
    pub fn known(&mut self) -> KnownMap {
        self.place_own();
        self.build_map();
        self.known.flush(&self.discs);
        self.known.group().map.clone()
    }

    /// This tick's own sensing joins the updates, if its place among the shares never came.
    fn place_own(&mut self) {
        if let Some(own) = self.own.take() {
            self.push(own);
        }
    }

    /// An update of the known map.
    #[inline(always)]
    fn push(&mut self, seen: Seen) {
        if let Some(d) = &mut self.digest {
            d.add(seen.tick, seen.role, seen.centre);
        }
        match &mut self.sightings {
            Some(s) if s.in_order(seen.tick) => s.note(seen),
            _ => {
                self.build_map();
                self.known.push(seen);
            }
        }
    }

    /// From sightings to a map (the updates that make it, applied at the next flush).
    fn build_map(&mut self) {
        if let Some(s) = self.sightings.take() {
            for seen in s.into_batch() {
                self.known.push(seen);
            }
        }
    }

    pub fn target(&self) -> Option<Tile> {
        self.target
    }

    /// Forget the current target (the agent stopped exploring).
    pub fn clear_target(&mut self) {
        self.target = None;
    }

    /// Phase 1: mark what this agent senses from `tile`; forget last tick's peer targets.
    pub fn sense(&mut self, tile: Tile, tick: u32) {
        self.place_own();
        self.known.flush_pending(&self.discs);
        self.own = Some(Seen {
            tick,
            role: self.me.role,
            centre: tile,
        });
        self.peer_targets.clear();
    }

    /// Phase 2-3: the shares of a tick, in sender order: [`Explorer::handle_share`] for each.
    pub fn handle_shares(&mut self, shares: &[MapShare], tick: u32) {
        for share in shares {
            self.handle_share(share, tick);
        }
    }

    /// Phase 2-3: another agent's share (the caller hands them over in sender order). Inlined
    /// always: in the loop of [`Explorer::handle_shares`] a call per share cost about as much
    /// as the share.
    #[inline(always)]
    pub fn handle_share(&mut self, share: &MapShare, tick: u32) {
        // The own sensing came first; it may move past shares of the same tick (they stamp the
        // same tick, in any order), but not past any other.
        if (share.from == self.me || self.own.is_some_and(|o| o.tick != tick))
            && let Some(own) = self.own.take()
        {
            self.push(own);
        }
        if share.from == self.me {
            return;
        }
        if !self.grid.contains(share.tile) {
            return;
        }
        self.push(Seen {
            tick,
            role: share.from.role,
            centre: share.tile,
        });
        if share.from.role == self.me.role
            && share.from.index < self.me.index
            && let Some(t) = share.target.filter(|&t| self.grid.contains(t))
        {
            self.peer_targets.push(t);
        }
    }

    /// Phase 5: up to `speed` steps toward the nearest frontier from `tile`. Empty when no
    /// frontier can be reached (the map is fully known for now): the agent waits.
    pub fn steps(&mut self, tile: Tile, tick: u32, speed: u32) -> Vec<Tile> {
        let mut out = Vec::with_capacity(speed as usize);
        self.steps_into(tile, tick, speed, &mut out);
        out
    }

    /// [`Explorer::steps`] into `out` (cleared first), which a caller may reuse tick after tick.
    pub fn steps_into(&mut self, tile: Tile, tick: u32, speed: u32, out: &mut Vec<Tile>) {
        out.clear();
        let mut cur = tile;
        self.target = None;
        self.place_own();
        if self.sightings.is_some() {
            if self.steps_from_shared(tile, tick, speed, out) {
                return;
            }
            out.clear();
            self.target = None;
            self.build_map();
        }
        self.known.flush(&self.discs);
        let mut group = self.known.group();
        let shared = self.field.as_deref().zip(self.digest);
        for _ in 0..speed {
            let peers = (self.frontier, self.peer_targets.as_slice(), self.radius);
            let found = if self.rules.is_paper() {
                nearest_frontier(&mut group, &self.grid, shared, peers, cur, tick)
            } else {
                ruled_frontier(&mut group, &self.grid, self.rules, peers, cur, tick)
            };
            let Some(found) = found else {
                break;
            };
            if self.target.is_none() {
                self.target = Some(found.goal);
            }
            out.push(found.first_step);
            cur = found.first_step;
        }
    }
}

impl Explorer {
    /// [`Explorer::steps_into`] read from the shared field alone, without a map: true if it
    /// answered every step. The same steps as `nearest_frontier` takes, which asks the field
    /// first too: before it, only a coordinated choice among peers' targets searches the map
    /// (not taken here), and a map with no tile unknown has a field with no frontier.
    fn steps_from_shared(
        &mut self,
        tile: Tile,
        tick: u32,
        speed: u32,
        out: &mut Vec<Tile>,
    ) -> bool {
        let Some((field, digest)) = self.field.as_deref().zip(self.digest) else {
            return false;
        };
        if self.frontier == Frontier::Coordinated && !self.peer_targets.is_empty() {
            return false;
        }
        let mut cur = tile;
        for _ in 0..speed {
            match field.nearest(&self.grid, tick, digest, cur) {
                None => return false,
                Some(None) => break,
                Some(Some(found)) => {
                    if self.target.is_none() {
                        self.target = Some(found.goal);
                    }
                    out.push(found.first_step);
                    cur = found.first_step;
                }
            }
        }
        true
    }
}

/// A coordinated choice's peers: the rule, the targets lower-id peers shared, the radius
/// around them that is left to them.
type Peers<'a> = (Frontier, &'a [Tile], f64);

/// The nearest frontier from `from` on the group's map (the explorer's own): the breadth-first
/// or Dijkstra search of `search/`, or the same answer read from the group's frontier field
/// when searches on this map have been costly enough to pay for one.
fn nearest_frontier(
    group: &mut Group,
    grid: &Grid,
    shared: Option<(&dyn SharedField, MapDigest)>,
    (frontier, peers, radius): Peers<'_>,
    from: Tile,
    tick: u32,
) -> Option<Found> {
    if group.map.none_unknown_at(tick) {
        // Every tile is known: no frontier anywhere, as a search over the whole map would say.
        return None;
    }
    let members = group.members();
    let Group {
        map: known,
        version,
        frontier: cache,
        searcher,
        ..
    } = group;
    if frontier == Frontier::Coordinated && !peers.is_empty() {
        let free_of_peers = |t: Tile| peers.iter().all(|&p| grid.euclid(p, t) >= radius);
        let found = searcher.nearest_frontier(grid, known, tick, from, free_of_peers);
        cache.add_work(searcher.reached());
        if found.is_some() {
            return found;
        }
    }
    let from_shared = || shared.and_then(|(f, digest)| f.nearest(grid, tick, digest, from));
    let found = match from_shared().or_else(|| {
        cache
            .field(*version, members, grid, known, tick)
            .and_then(|f| f.nearest(grid, from))
    }) {
        Some(answer) => answer,
        None => {
            let found = searcher.nearest_frontier(grid, known, tick, from, |_| true);
            cache.add_work(searcher.reached());
            found
        }
    };
    if found.is_none() {
        // No frontier can be reached: perhaps none is left at all, which the next calls
        // then see at once (`KnownMap::none_unknown_at`).
        known.note_all_seen();
    }
    found
}

/// The frontier of the authors' rules from `from` on the group's map ([`Rules`]; no frontier
/// field answers for them): with a coordinated choice, first among the frontiers clear of the
/// peers' targets, then, if none, among all, as `nearest_frontier`.
fn ruled_frontier(
    group: &mut Group,
    grid: &Grid,
    rules: Rules,
    (frontier, peers, radius): Peers<'_>,
    from: Tile,
    tick: u32,
) -> Option<Found> {
    if group.map.none_unknown_at(tick) {
        return None;
    }
    let Group {
        map: known,
        searcher,
        ..
    } = group;
    if frontier == Frontier::Coordinated && !peers.is_empty() {
        let free_of_peers = |t: Tile| peers.iter().all(|&p| grid.euclid(p, t) >= radius);
        let found = searcher.ruled_frontier(grid, known, tick, from, rules, free_of_peers);
        if found.is_some() {
            return found;
        }
    }
    let found = searcher.ruled_frontier(grid, known, tick, from, rules, |_| true);
    if found.is_none() {
        known.note_all_seen();
    }
    found
}
