//! Tests of known_map.rs.
use crate::ground::grid::Connectivity;
use crate::maps::known_map::*;

#[test]
fn disc_of_radius_three_has_25_tiles() {
    let g = Grid::open(20, 20, Connectivity::Four);
    let d = Disc::new(3.0);
    assert_eq!(d.tiles(&g, g.tile(10, 10)).count(), 25);
    assert_eq!(Disc::new(1.0).tiles(&g, g.tile(10, 10)).count(), 1);
    // Clipped at the corner: the quarter disc.
    assert_eq!(d.tiles(&g, 0).count(), 9);
}

#[test]
fn spans_cover_the_clipped_disc_in_order() {
    for (w, h) in [(1, 1), (3, 7), (20, 20), (13, 9)] {
        let g = Grid::open(w, h, Connectivity::Four);
        for r in [0.5, 1.0, 2.5, 3.0, 4.2] {
            let d = Disc::new(r);
            for c in 0..g.len() as Tile {
                let spans: Vec<Tile> = d.spans(&g, c).flatten().map(|t| t as Tile).collect();
                let tiles: Vec<Tile> = d.tiles(&g, c).collect();
                assert_eq!(spans, tiles, "{w}x{h} radius {r} centre {c}");
                let mut each = Vec::new();
                d.for_each_span(&g, c, |a, b| each.extend(a as Tile..b as Tile));
                assert_eq!(each, tiles, "{w}x{h} radius {r} centre {c}");
            }
        }
    }
}

#[test]
fn the_all_seen_bound_is_never_wrong() {
    let g = Grid::open(4, 1, Connectivity::Four);
    let mut m = KnownMap::new(4, Some(10));
    m.note_all_seen();
    assert!(!m.none_unknown_at(0), "nothing seen yet");
    for t in 0..3 {
        m.see(t, 5);
    }
    m.note_all_seen();
    assert!(!m.none_unknown_at(5), "tile 3 never seen");
    m.see(3, 7);
    assert!(!m.none_unknown_at(7), "the bound is only made by a look");
    m.note_all_seen();
    // Every tile seen at 5 or later: all known up to tick 15, tile 0-2 forgotten at 16.
    assert!(m.none_unknown_at(15) && !m.none_unknown_at(16));
    assert!(!m.is_known(0, 16));
    // A sighting keeps the bound true (an older stamp lowers it).
    m.see(1, 2);
    assert!(m.none_unknown_at(12) && !m.none_unknown_at(13));
    assert!(!m.is_known(1, 13));
    // An undo brings back older stamps: no bound.
    let disc = Disc::new(1.0);
    let mut undo = Undo::default();
    m.see_disc_undoable(&g, &disc, 0, 20, &mut undo);
    m.undo(&g, [(&disc, None, 0)].into_iter(), &undo);
    assert!(!m.none_unknown_at(12));
    // Maps that know the same are equal, whatever bound they carry.
    let mut other = m.clone();
    other.note_all_seen();
    assert_eq!(m, other);
}

#[test]
fn rim_marks_make_unknown_tiles_frontiers_until_they_are_seen() {
    let g = Grid::new(
        6,
        1,
        [false, false, false, false, false, true].to_vec(),
        Connectivity::Four,
    );
    let mut m = KnownMap::with_rim(6, Some(10));
    m.see(0, 3);
    // Tile 0 is known at 5: not marked; 1 and 2 are; 5 is blocked.
    for t in [0, 1, 2, 5] {
        m.mark_rim_tile(&g, t, 5);
    }
    let frontiers = |m: &KnownMap, tick| {
        (0..6)
            .filter(|&t| m.is_rim_frontier(&g, t, tick))
            .collect::<Vec<Tile>>()
    };
    assert_eq!(frontiers(&m, 5), [1, 2]);
    assert_eq!(frontiers(&m, 9), [1, 2]);
    // Seen: no longer a frontier, not even once forgotten, until it is marked again.
    m.see(1, 7);
    assert_eq!(frontiers(&m, 7), [2]);
    assert_eq!(frontiers(&m, 30), [2]);
    m.mark_rim_tile(&g, 1, 30);
    assert_eq!(frontiers(&m, 30), [1, 2]);
    // Tile 0 (seen at 3, forget after 10) is a frontier in the tick it is forgotten only,
    // though it was on a rim while it was known.
    assert_eq!(frontiers(&m, 13), [2]);
    assert_eq!(frontiers(&m, 14), [0, 2]);
    assert_eq!(frontiers(&m, 15), [2]);
    // A map without rim marks has no rim frontier; the edge frontiers are another thing.
    let mut plain = KnownMap::new(6, Some(10));
    plain.mark_rim_tile(&g, 2, 5);
    assert!(!plain.has_rim() && (0..6).all(|t| !plain.is_rim_frontier(&g, t, 14)));
}

#[test]
fn a_tile_seen_and_marked_in_one_tick_is_no_frontier_in_either_order() {
    let g = Grid::open(1, 1, Connectivity::Four);
    let (mut a, mut b) = (
        KnownMap::with_rim(1, Some(4)),
        KnownMap::with_rim(1, Some(4)),
    );
    a.mark_rim_tile(&g, 0, 2);
    a.see(0, 2);
    b.see(0, 2);
    b.mark_rim_tile(&g, 0, 2);
    for tick in 2..12 {
        let both = (
            a.is_rim_frontier(&g, 0, tick),
            b.is_rim_frontier(&g, 0, tick),
        );
        // Forgotten at 7: a frontier for that tick only.
        assert_eq!(both, (tick == 7, tick == 7), "tick {tick}");
    }
}

#[test]
fn forgetting_and_frontiers() {
    let g = Grid::open(5, 1, Connectivity::Four);
    let mut m = KnownMap::new(5, Some(10));
    m.see(2, 0);
    m.see(3, 5);
    assert!(m.is_known(2, 10));
    assert!(!m.is_known(2, 11));
    assert!(m.is_frontier(&g, 2, 0));
    assert!(m.is_frontier(&g, 3, 6));
    assert!(!m.is_frontier(&g, 0, 6));
    let forever = KnownMap {
        forget_after: None,
        ..m.clone()
    };
    assert!(forever.is_known(2, 1_000_000));
}
