//! The authors' frontier rules on small hand-drawn maps (SPEC section 3): the first ring that
//! holds a frontier wins over a nearer frontier by path in a farther ring; ties go by the ring's
//! scan order (offset along a side, then side x+k, x-k, y+k, y-k; a corner with its first side),
//! not by tile index; walls lengthen paths and a ring none of whose frontiers can be reached
//! gives way to the next; by path a path ends on a rim tile but never crosses an unknown one,
//! by rings it plans on the grid.

use hgmp_model::grid::{Connectivity, Grid, Tile};
use hgmp_model::known_map::KnownMap;
use hgmp_model::params::{FrontierKind, FrontierSearch};
use hgmp_model::search::{Rules, Searcher};

/// A map drawn row by row: `#` blocked (and known), `.` known, `?` unknown, `R` unknown and marked on a
/// rim, `H` the hunter (known). Returns the grid, the known map (at tick 0) and the start.
fn draw(rows: &[&str]) -> (Grid, KnownMap, Tile) {
    let cells: Vec<Vec<char>> = rows
        .iter()
        .map(|r| r.chars().filter(|c| !c.is_whitespace()).collect())
        .collect();
    let (w, h) = (cells[0].len() as u32, cells.len() as u32);
    let blocked = cells.iter().flatten().map(|&c| c == '#').collect();
    let grid = Grid::new(w, h, blocked, Connectivity::Four);
    let mut known = KnownMap::with_rim(grid.len(), None);
    let mut start = None;
    for (t, &c) in cells.iter().flatten().enumerate() {
        let t = t as Tile;
        match c {
            // Blocked tiles are seen as any other (a disc stamps every tile it covers).
            '.' | 'H' | '#' => known.see(t, 0),
            'R' => known.mark_rim_tile(&grid, t, 0),
            _ => {}
        }
        if c == 'H' {
            start = Some(t);
        }
    }
    (grid, known, start.expect("an H on the map"))
}

/// The goal and first step `rules` choose, as (x, y) pairs.
fn choose(
    map: &(Grid, KnownMap, Tile),
    search: FrontierSearch,
    kind: FrontierKind,
) -> Option<((u32, u32), (u32, u32))> {
    let (grid, known, start) = map;
    let rules = Rules { search, kind };
    Searcher::new(grid.len())
        .ruled_frontier(grid, known, 0, *start, rules, |_| true)
        .map(|f| (grid.xy(f.goal), grid.xy(f.first_step)))
}

use FrontierKind::{Edge, Rim};
use FrontierSearch::{Path, Rings};

#[test]
fn the_first_ring_with_a_frontier_wins_over_a_nearer_one_by_path() {
    // R at (5, 3) is in ring 2, six steps away round the wall; R at (3, 0), in ring 3, is three
    // steps straight up.
    let map = draw(&[
        ". . . R . . . . .",
        ". . . . . . . . .",
        ". . . . # . . . .",
        ". . . H # R . . .",
        ". . . . # . . . .",
        ". . . . . . . . .",
        ". . . . . . . . .",
    ]);
    assert_eq!(choose(&map, Path, Rim), Some(((3, 0), (3, 2))));
    // Round the wall over the top or the bottom: the lower first step (3, 2) is taken.
    assert_eq!(choose(&map, Rings, Rim), Some(((5, 3), (3, 2))));
}

#[test]
fn edge_frontiers_go_by_rings_too() {
    // The unknown (6, 3) makes (5, 3) a frontier in ring 2, eight steps round the wall; the
    // unknown corner (0, 0) makes (1, 0) and (0, 1) frontiers in ring 3, five steps away.
    let map = draw(&[
        "? . . . . . .",
        ". . . . # . .",
        ". . . . # . .",
        ". . . H # . ?",
        ". . . . # . .",
        ". . . . # . .",
        ". . . . . . .",
    ]);
    assert_eq!(choose(&map, Path, Edge), Some(((1, 0), (3, 2))));
    assert_eq!(choose(&map, Rings, Edge), Some(((5, 3), (3, 2))));
}

/// An open 9 x 9 known map, the hunter at (4, 4), rim frontiers at `marks`.
fn open_with(marks: &[(u32, u32)]) -> (Grid, KnownMap, Tile) {
    let rows: Vec<String> = (0..9)
        .map(|y| {
            (0..9)
                .map(|x| match (x, y) {
                    (4, 4) => 'H',
                    p if marks.contains(&p) => 'R',
                    _ => '.',
                })
                .collect()
        })
        .collect();
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    draw(&rows)
}

fn ring_goal(marks: &[(u32, u32)]) -> (u32, u32) {
    choose(&open_with(marks), Rings, Rim).expect("a frontier").0
}

fn path_goal(marks: &[(u32, u32)]) -> (u32, u32) {
    choose(&open_with(marks), Path, Rim).expect("a frontier").0
}

#[test]
fn ties_go_by_side_x_plus_then_x_minus_then_y_plus_then_y_minus() {
    // Two steps away each. The lowest tile index would take the second of each pair.
    assert_eq!(ring_goal(&[(6, 4), (2, 4)]), (6, 4));
    assert_eq!(path_goal(&[(6, 4), (2, 4)]), (2, 4));
    assert_eq!(ring_goal(&[(4, 6), (4, 2)]), (4, 6));
    assert_eq!(path_goal(&[(4, 6), (4, 2)]), (4, 2));
    assert_eq!(ring_goal(&[(2, 4), (4, 6)]), (2, 4));
    assert_eq!(ring_goal(&[(4, 2), (4, 6), (2, 4), (6, 4)]), (6, 4));
}

#[test]
fn ties_go_by_offset_along_a_side_before_the_side() {
    // Three steps away each: (3, 6) is at offset -1 of side y+2, (6, 5) at offset +1 of side
    // x+2; the smaller offset comes first, whatever the side (tile index: (6, 5)).
    assert_eq!(ring_goal(&[(6, 5), (3, 6)]), (3, 6));
    assert_eq!(path_goal(&[(6, 5), (3, 6)]), (6, 5));
    // Along one side from -k up: (6, 3) before (6, 5). At offset +1 side x+2, (6, 5), comes
    // before side y-2, (5, 2), and both after offset -1.
    assert_eq!(ring_goal(&[(6, 5), (6, 3)]), (6, 3));
    assert_eq!(ring_goal(&[(5, 2), (6, 3)]), (6, 3));
    assert_eq!(ring_goal(&[(5, 2), (6, 5)]), (6, 5));
}

#[test]
fn a_corner_is_found_with_the_first_of_its_two_sides() {
    // The four corners of ring 2, four steps away each. (6, 2) is side x+2 at offset -2;
    // (2, 2) side x-2 at -2; (2, 6) is side x-2 at +2 but side y+2 at -2, so it comes third;
    // (6, 6) is last (offset +2 on every side it is on).
    let mut corners = vec![(6, 6), (2, 6), (2, 2), (6, 2)];
    for want in [(6, 2), (2, 2), (2, 6), (6, 6)] {
        assert_eq!(ring_goal(&corners), want, "{corners:?}");
        corners.retain(|&c| c != want);
    }
    // By tile index (2, 2) would come first.
    assert_eq!(path_goal(&[(6, 6), (2, 6), (2, 2), (6, 2)]), (2, 2));
    // A corner against the side it is found with comes after that side's lower offsets.
    assert_eq!(ring_goal(&[(2, 6), (3, 6)]), (3, 6));
}

#[test]
fn walls_lengthen_paths_and_an_unreachable_ring_gives_way() {
    // Ring 2's only frontier, (6, 3), is walled in. Ring 4 has two, seven steps away each:
    // (1, 8) on side y+4 at offset -3 comes before (8, 7) on side x+4 at offset +3 (the lower
    // tile index). The first step toward (1, 8): left, the lower of left and down.
    let map = draw(&[
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . . . . # # # .",
        ". . . . . # R # .",
        ". . . . H # # # .",
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . . . . . . . R",
        ". R . . . . . . .",
    ]);
    assert_eq!(choose(&map, Rings, Rim), Some(((1, 8), (3, 4))));
    assert_eq!(choose(&map, Path, Rim), Some(((8, 7), (4, 5))));
    // A wall turns a tie of the scan order into a longer path: (6, 4) on side x+2 would come
    // before (2, 4) on side x-2, but it is now four steps away against two.
    assert_eq!(ring_goal(&[(6, 4), (2, 4)]), (6, 4));
    let map = draw(&[
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . R . H # R . .",
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . . . . . . . .",
        ". . . . . . . . .",
    ]);
    assert_eq!(choose(&map, Rings, Rim), Some(((2, 4), (3, 4))));
}

#[test]
fn by_path_a_path_ends_on_a_rim_tile_and_by_rings_it_crosses_unknown_ones() {
    // (2, 0) is two tiles up, but through the unknown (2, 1): four steps round it. (4, 1) is
    // three steps.
    let map = draw(&[". . R . .", ". . ? . R", ". . H . ."]);
    assert_eq!(choose(&map, Path, Rim), Some(((4, 1), (3, 2))));
    // The search of rings plans on the grid, across unknown tiles: (2, 0) is two steps.
    assert_eq!(choose(&map, Rings, Rim), Some(((2, 0), (2, 1))));
    // No frontier at all: nothing to head for.
    let map = draw(&[". . . . .", ". . ? . .", ". . H . ."]);
    assert_eq!(choose(&map, Path, Rim), None);
    assert_eq!(choose(&map, Rings, Rim), None);
}
