//! The team's common knowledge of the map: for each tile, the tick it was last seen. In perpetual
//! mode a tile seen more than `forget_after` ticks ago is unknown again. Every hunter keeps its
//! own copy, updated from the shares of phase 2; the world keeps one too (for respawns). Since
//! all copies get the same updates, they agree, and explorers in one process that provably
//! agree hold one copy between them (`team_map.rs`). With rim frontiers (`rim.rs`) an
//! explorer's copy also keeps, for each tile, the tick it was last marked on an agent's rim.

use crate::ground::grid::{Grid, Tile};
use crate::ground::ids::Role;
use crate::ground::params::{FrontierKind, Params};
use crate::maps::rim::Rim;

const NEVER: u32 = u32::MAX;

/// The tiles an agent at `tile` senses: Euclidean distance (between tile centres) `< radius`.
#[derive(Clone, Debug)]
pub struct Disc {
    offsets: Vec<(i32, i32)>,
    /// The same tiles as rows `(dy, dx_min, dx_max)`, ascending: a disc's row is one span.
    rows: Vec<(i32, i32, i32)>,
    /// The largest `|dx|` and `|dy|` of a tile: a centre this far from every edge needs no
    /// clipping.
    reach_x: i32,
    reach_y: i32,
}

impl Disc {
    pub fn new(radius: f64) -> Self {
        let r = radius.ceil() as i32;
        let mut offsets = Vec::new();
        for dy in -r..=r {
            for dx in -r..=r {
                if ((dx * dx + dy * dy) as f64) < radius * radius {
                    offsets.push((dx, dy));
                }
            }
        }
        let mut rows: Vec<(i32, i32, i32)> = Vec::new();
        for &(dx, dy) in &offsets {
            match rows.last_mut() {
                Some(row) if row.0 == dy => row.2 = dx,
                _ => rows.push((dy, dx, dx)),
            }
        }
        let reach_x = rows
            .iter()
            .map(|r| r.1.abs().max(r.2.abs()))
            .max()
            .unwrap_or(0);
        let reach_y = rows.iter().map(|r| r.0.abs()).max().unwrap_or(0);
        Disc {
            offsets,
            rows,
            reach_x,
            reach_y,
        }
    }

    /// [`Disc::spans`] as calls `f(start, end)`, without clipping a disc that lies inside the
    /// grid (the usual case): the loops that stamp discs.
    #[inline]
    pub(crate) fn for_each_span(&self, grid: &Grid, centre: Tile, mut f: impl FnMut(usize, usize)) {
        let (cx, cy) = grid.xy(centre);
        let (w, h) = (grid.width() as i32, grid.height() as i32);
        let (cx, cy) = (cx as i32, cy as i32);
        if cx >= self.reach_x
            && cx + self.reach_x < w
            && cy >= self.reach_y
            && cy + self.reach_y < h
        {
            let c = centre as i32;
            for &(dy, lo, hi) in &self.rows {
                let start = c + dy * w;
                f((start + lo) as usize, (start + hi) as usize + 1);
            }
        } else {
            for span in self.spans(grid, centre) {
                f(span.start, span.end);
            }
        }
    }

    /// The disc around `centre` clipped to the grid, as ascending runs `start..end` of tiles.
    pub fn spans(
        &self,
        grid: &Grid,
        centre: Tile,
    ) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let (cx, cy) = grid.xy(centre);
        let (w, h) = (grid.width() as i32, grid.height() as i32);
        let (cx, cy) = (cx as i32, cy as i32);
        self.rows.iter().filter_map(move |&(dy, lo, hi)| {
            let y = cy + dy;
            let (x0, x1) = ((cx + lo).max(0), (cx + hi).min(w - 1));
            (y >= 0 && y < h && x0 <= x1).then(|| (y * w + x0) as usize..(y * w + x1) as usize + 1)
        })
    }

    /// The tiles of the disc around `centre` that lie on the grid, ascending.
    pub fn tiles(&self, grid: &Grid, centre: Tile) -> impl Iterator<Item = Tile> + '_ {
        let (cx, cy) = grid.xy(centre);
        let (w, h) = (grid.width() as i32, grid.height() as i32);
        self.offsets.iter().filter_map(move |&(dx, dy)| {
            let (x, y) = (cx as i32 + dx, cy as i32 + dy);
            (x >= 0 && y >= 0 && x < w && y < h).then(|| (y * w + x) as Tile)
        })
    }
}

/// The sensing discs of the three roles, from the parameters: every agent can mark any
/// sender's disc. Plain data, the same for every agent of a mission (one `Arc<Discs>` a
/// process).
#[derive(Clone, Debug)]
pub struct Discs {
    pub hunter: Disc,
    pub gatherer: Disc,
    pub generalist: Disc,
    /// The rings beyond the discs, by role, where frontiers are rim tiles.
    rims: Option<[Rim; 3]>,
}

impl Discs {
    pub fn new(params: &Params) -> Self {
        let rims = (params.hunter_frontier_kind == FrontierKind::Rim).then(|| {
            [
                Rim::new(params.hunter_sensing_radius),
                Rim::new(params.gatherer_sensing_radius),
                Rim::new(params.hunter_sensing_radius),
            ]
        });
        Discs {
            hunter: Disc::new(params.hunter_sensing_radius),
            gatherer: Disc::new(params.gatherer_sensing_radius),
            // Generalists explore like hunters and see as far.
            generalist: Disc::new(params.hunter_sensing_radius),
            rims,
        }
    }

    pub fn of(&self, role: Role) -> &Disc {
        match role {
            Role::Hunter => &self.hunter,
            Role::Gatherer => &self.gatherer,
            Role::Generalist => &self.generalist,
        }
    }

    /// The ring beyond `role`'s disc, where frontiers are rim tiles (none otherwise).
    pub fn rim(&self, role: Role) -> Option<&Rim> {
        let i = match role {
            Role::Hunter => 0,
            Role::Gatherer => 1,
            Role::Generalist => 2,
        };
        self.rims.as_ref().map(|r| &r[i])
    }
}

/// The stamps some updates overwrote, in the order of the updates and of their spans (the
/// updates themselves say where they go back: [`KnownMap::undo`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct Undo {
    /// `stamps[..len]`; the rest is room kept from earlier records (grown, never shrunk, so a
    /// disc's room is there without writing it first).
    stamps: Vec<u32>,
    len: usize,
    /// The rim marks the updates' rings overwrote, every tile of each ring on the grid.
    rims: Vec<u32>,
}

impl Undo {
    pub fn clear(&mut self) {
        self.len = 0;
        self.rims.clear();
    }
}

/// Last-seen stamps of every tile.
#[derive(Clone, Debug)]
pub struct KnownMap {
    last_seen: Vec<u32>,
    /// The last tick each tile was marked on an agent's rim while unknown (empty: the map keeps
    /// no rim marks).
    rim: Vec<u32>,
    /// `None`: nothing is ever forgotten.
    forget_after: Option<u32>,
    /// `Some(m)`: every tile has been seen, none before tick `m` (a bound that sightings keep
    /// true; [`KnownMap::note_all_seen`] makes it exact). `None`: not known to hold.
    all_seen_since: Option<u32>,
}

/// Maps are equal when they know the same: the bound they carry is a cache.
impl PartialEq for KnownMap {
    fn eq(&self, other: &Self) -> bool {
        self.last_seen == other.last_seen
            && self.forget_after == other.forget_after
            && self.rim == other.rim
    }
}

impl KnownMap {
    pub fn new(tiles: usize, forget_after: Option<u32>) -> Self {
        KnownMap {
            last_seen: vec![NEVER; tiles],
            rim: Vec::new(),
            forget_after,
            all_seen_since: None,
        }
    }

    /// An empty map that keeps rim marks ([`KnownMap::mark_rim`]).
    pub fn with_rim(tiles: usize, forget_after: Option<u32>) -> Self {
        KnownMap {
            rim: vec![NEVER; tiles],
            ..KnownMap::new(tiles, forget_after)
        }
    }

    /// Whether the map keeps rim marks.
    pub fn has_rim(&self) -> bool {
        !self.rim.is_empty()
    }

    /// Mark the free tiles of `rim` around `centre` that are unknown at `tick` (nothing on a map
    /// that keeps no rim marks). A tile seen in the same tick is known whichever comes first,
    /// and a mark counts only if it is later than the last sighting, so the marks of one tick
    /// may come in any order.
    pub fn mark_rim(&mut self, grid: &Grid, rim: &Rim, centre: Tile, tick: u32) {
        if self.rim.is_empty() {
            return;
        }
        let at = KnownAt {
            last_seen: &self.last_seen,
            oldest: self.forget_after.map_or(0, |f| tick.saturating_sub(f)),
        };
        let marks = &mut self.rim;
        rim.for_each(grid, centre, |t| {
            if !at.is_known(t) && grid.is_free(t) {
                marks[t as usize] = tick;
            }
        });
    }

    /// [`KnownMap::mark_rim`] for one tile: marked if it is free and unknown at `tick`.
    #[inline]
    pub fn mark_rim_tile(&mut self, grid: &Grid, tile: Tile, tick: u32) {
        if !self.rim.is_empty() && grid.is_free(tile) && !self.is_known(tile, tick) {
            self.rim[tile as usize] = tick;
        }
    }

    /// A rim frontier at `tick`: a free unknown tile marked on a rim since it was last seen, or
    /// one forgotten in this very tick (SPEC section 3). Never on a map without rim marks.
    #[inline]
    pub fn is_rim_frontier(&self, grid: &Grid, tile: Tile, tick: u32) -> bool {
        self.rims_at(tick)
            .is_some_and(|r| r.is_frontier(grid, tile))
    }

    /// The rim frontiers at `tick`, for loops that ask about many tiles (none on a map without
    /// rim marks).
    #[inline]
    pub(crate) fn rims_at(&self, tick: u32) -> Option<RimsAt<'_>> {
        (!self.rim.is_empty()).then(|| RimsAt {
            known: self.at(tick),
            rim: &self.rim,
            // The stamp of a tile forgotten in this very tick: `tick - seen = forget + 1`.
            forgotten: self
                .forget_after
                .and_then(|f| tick.checked_sub(f.saturating_add(1))),
        })
    }

    /// Ticks after which a seen tile is unknown again; `None`: never.
    pub fn forget_after(&self) -> Option<u32> {
        self.forget_after
    }

    pub fn see(&mut self, tile: Tile, tick: u32) {
        self.seen_at(tick);
        self.last_seen[tile as usize] = tick;
    }

    /// Stamps of `tick` are being written: the bound on the oldest stamp still holds with it.
    #[inline]
    fn seen_at(&mut self, tick: u32) {
        if let Some(m) = &mut self.all_seen_since {
            *m = (*m).min(tick);
        }
    }

    /// Whether no tile is unknown at `tick` (then there is no frontier), as far as the bound
    /// of [`KnownMap::note_all_seen`] tells: false may be wrong, true never is.
    #[inline]
    pub fn none_unknown_at(&self, tick: u32) -> bool {
        let oldest = self.forget_after.map_or(0, |f| tick.saturating_sub(f));
        self.all_seen_since.is_some_and(|m| m >= oldest)
    }

    /// Look at every stamp for the bound of [`KnownMap::none_unknown_at`]: one pass over the
    /// map, which a search that found no frontier pays for once, instead of a search over
    /// the whole known map at every later call while the map stays fully known.
    pub fn note_all_seen(&mut self) {
        // Stamps are ticks, below NEVER: the largest is NEVER if any tile was never seen.
        let (oldest, newest) = self
            .last_seen
            .iter()
            .fold((NEVER, 0), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        self.all_seen_since = (newest != NEVER).then_some(oldest);
    }

    /// Mark every tile of `disc` around `centre` as seen at `tick`.
    pub fn see_disc(&mut self, grid: &Grid, disc: &Disc, centre: Tile, tick: u32) {
        self.seen_at(tick);
        let last_seen = &mut self.last_seen;
        disc.for_each_span(grid, centre, |a, b| fill_row(&mut last_seen[a..b], tick));
    }

    /// [`KnownMap::see_disc`], calling `f(start, end)` for each span after stamping it: a look
    /// at the same tiles in the same pass.
    #[inline(always)]
    pub(crate) fn see_disc_and(
        &mut self,
        grid: &Grid,
        disc: &Disc,
        centre: Tile,
        tick: u32,
        mut f: impl FnMut(usize, usize),
    ) {
        self.seen_at(tick);
        let last_seen = &mut self.last_seen;
        disc.for_each_span(grid, centre, |a, b| {
            fill_row(&mut last_seen[a..b], tick);
            f(a, b);
        });
    }

    /// As [`KnownMap::see_disc`], saving in `undo` the stamps it overwrites.
    pub(crate) fn see_disc_undoable(
        &mut self,
        grid: &Grid,
        disc: &Disc,
        centre: Tile,
        tick: u32,
        undo: &mut Undo,
    ) {
        self.seen_at(tick);
        let last_seen = &mut self.last_seen;
        // Room for the whole disc, of which the clipped one may use less.
        let mut end = undo.len;
        if undo.stamps.len() < end + disc.offsets.len() {
            undo.stamps
                .resize((end + disc.offsets.len()).max(2 * end), 0);
        }
        disc.for_each_span(grid, centre, |a, b| {
            let row = &mut last_seen[a..b];
            copy_row(&mut undo.stamps[end..end + row.len()], row);
            fill_row(row, tick);
            end += row.len();
        });
        undo.len = end;
    }

    /// As [`KnownMap::mark_rim`], saving in `undo` the marks of the ring's tiles.
    pub(crate) fn mark_rim_undoable(
        &mut self,
        grid: &Grid,
        rim: &Rim,
        centre: Tile,
        tick: u32,
        undo: &mut Undo,
    ) {
        if self.rim.is_empty() {
            return;
        }
        let marks = &self.rim;
        rim.for_each(grid, centre, |t| undo.rims.push(marks[t as usize]));
        self.mark_rim(grid, rim, centre, tick);
    }

    /// Put back the stamps (and rim marks) `undo` saved while `updates` (discs, rings where
    /// marked, and centres, in the order they were seen) were applied: latest first.
    pub(crate) fn undo<'d>(
        &mut self,
        grid: &Grid,
        updates: impl DoubleEndedIterator<Item = (&'d Disc, Option<&'d Rim>, Tile)>,
        undo: &Undo,
    ) {
        // Older stamps come back.
        self.all_seen_since = None;
        let mut end = undo.len;
        let mut rims_end = undo.rims.len();
        let mut spans = Vec::new();
        let mut ring = Vec::new();
        for (disc, rim, centre) in updates.rev() {
            if let Some(rim) = rim.filter(|_| self.has_rim()) {
                // Marked after the disc was seen: put back first.
                ring.clear();
                rim.for_each(grid, centre, |t| ring.push(t));
                let from = rims_end - ring.len();
                for (&t, &mark) in ring.iter().zip(&undo.rims[from..rims_end]) {
                    self.rim[t as usize] = mark;
                }
                rims_end = from;
            }
            spans.clear();
            disc.for_each_span(grid, centre, |a, b| spans.push(a..b));
            let len: usize = spans.iter().map(|s| s.len()).sum();
            let mut from = end - len;
            for span in &spans {
                let n = span.len();
                self.last_seen[span.clone()].copy_from_slice(&undo.stamps[from..from + n]);
                from += n;
            }
            end -= len;
        }
        debug_assert_eq!((end, rims_end), (0, 0), "the undo record of other updates");
    }

    #[inline]
    pub fn is_known(&self, tile: Tile, tick: u32) -> bool {
        self.at(tick).is_known(tile)
    }

    /// The map as known at `tick`, for loops that ask about many tiles.
    #[inline]
    pub(crate) fn at(&self, tick: u32) -> KnownAt<'_> {
        KnownAt {
            last_seen: &self.last_seen,
            // `tick - seen <= f` (saturating), as `seen >= tick - f`.
            oldest: self.forget_after.map_or(0, |f| tick.saturating_sub(f)),
        }
    }

    /// A known free tile with an unknown tile among its four orthogonal cells.
    #[inline]
    pub fn is_frontier(&self, grid: &Grid, tile: Tile, tick: u32) -> bool {
        if !grid.is_free(tile) || !self.is_known(tile, tick) {
            return false;
        }
        let (x, y) = grid.xy(tile);
        let w = grid.width();
        (x > 0 && !self.is_known(tile - 1, tick))
            || (x + 1 < w && !self.is_known(tile + 1, tick))
            || (y > 0 && !self.is_known(tile - w, tick))
            || (y + 1 < grid.height() && !self.is_known(tile + w, tick))
    }

    /// Number of tiles known at `tick`.
    pub fn known_count(&self, tick: u32) -> usize {
        (0..self.last_seen.len() as Tile)
            .filter(|&t| self.is_known(t, tick))
            .count()
    }
}

/// `row.fill(v)` for the short rows of a disc: a row of 4 to 8 stamps is two overlapping
/// stores of 4.
#[inline(always)]
fn fill_row(row: &mut [u32], v: u32) {
    let n = row.len();
    if (4..=8).contains(&n) {
        row[..4].copy_from_slice(&[v; 4]);
        row[n - 4..].copy_from_slice(&[v; 4]);
    } else {
        row.fill(v);
    }
}

/// `to.copy_from_slice(from)` in the same way.
#[inline(always)]
fn copy_row(to: &mut [u32], from: &[u32]) {
    let n = from.len();
    debug_assert_eq!(to.len(), n);
    if (4..=8).contains(&n) {
        to[..4].copy_from_slice(&from[..4]);
        to[n - 4..].copy_from_slice(&from[n - 4..]);
    } else {
        to.copy_from_slice(from);
    }
}

/// The rim frontiers of a map at one tick ([`KnownMap::is_rim_frontier`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RimsAt<'a> {
    known: KnownAt<'a>,
    rim: &'a [u32],
    forgotten: Option<u32>,
}

impl RimsAt<'_> {
    #[inline]
    pub fn is_frontier(&self, grid: &Grid, tile: Tile) -> bool {
        if self.known.is_known(tile) || !grid.is_free(tile) {
            return false;
        }
        let (seen, mark) = (self.known.last_seen[tile as usize], self.rim[tile as usize]);
        let marked = mark != NEVER && (seen == NEVER || mark > seen);
        marked || (seen != NEVER && Some(seen) == self.forgotten)
    }
}

/// A known map at one tick: whether a tile is known is two comparisons.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KnownAt<'a> {
    last_seen: &'a [u32],
    /// The oldest stamp still known.
    oldest: u32,
}

impl KnownAt<'_> {
    #[inline]
    pub fn is_known(&self, tile: Tile) -> bool {
        // `oldest <= seen < NEVER`, in one comparison.
        let seen = self.last_seen[tile as usize];
        seen.wrapping_sub(self.oldest) < NEVER.wrapping_sub(self.oldest)
    }
}

#[cfg(test)]
#[path = "known_map_tests.rs"]
mod tests;
