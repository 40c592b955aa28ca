//! Tests of `fields.rs`: a field written by one side and read by the other, on a real file.

use super::*;
use crate::test_env::env;
use hgmp_model::explore::{Discs, Explorer};
use hgmp_model::messages::{AgentId, MapShare, Role};
use hgmp_model::params::{Connectivity, Params};
use hgmp_model::sharing::Sharing;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// The field of a map of `grid` with a few discs seen at `tick`, and the map's digest.
fn field_of(grid: &Grid, discs: &Discs, tick: u32) -> (MapDigest, FrontierField) {
    let mut map = hgmp_model::known_map::KnownMap::new(grid.len(), None);
    let mut digest = MapDigest::default();
    for c in [45, 210, 333] {
        map.see_disc(grid, discs.of(Role::Hunter), c, tick);
        digest.add(tick, Role::Hunter, c);
    }
    let mut field = FrontierField::default();
    field.compute(grid, &map, tick);
    (digest, field)
}

#[test]
fn a_reader_answers_for_the_tick_and_digest_written_only() {
    let env = env();
    let grid = Grid::open(20, 20, Connectivity::Four);
    let discs = Discs::new(&Params::paper());
    let (digest, field) = field_of(&grid, &discs, 3);
    let writer = FieldWriter::create(&env, grid.len()).unwrap();
    let reader = FieldReader::open(&env).unwrap().expect("the file is there");
    assert_eq!(
        reader.nearest(&grid, 3, digest, 0),
        None,
        "nothing written yet"
    );
    writer.publish(3, digest, &field);
    for from in [0, 19, 200, 399] {
        assert_eq!(
            reader.nearest(&grid, 3, digest, from),
            field.nearest(&grid, from)
        );
    }
    let other = MapDigest(digest.0 ^ 1, digest.1);
    assert_eq!(reader.nearest(&grid, 3, other, 0), None, "another map");
    assert_eq!(
        reader.nearest(&grid, 5, digest, 0),
        None,
        "another tick, same slot"
    );
    assert_eq!(reader.nearest(&grid, 4, digest, 0), None, "the other slot");
    // Mid-write (odd sequence): no answer.
    let (slot, _) = reader.0.slot(3);
    slot.seq.fetch_add(1, Ordering::SeqCst);
    assert_eq!(reader.nearest(&grid, 3, digest, 0), None);
    // A grid of another size: no answer.
    let small = Grid::open(10, 10, Connectivity::Four);
    slot.seq.fetch_add(1, Ordering::SeqCst);
    assert_eq!(reader.nearest(&small, 3, digest, 0), None);
}

#[test]
fn a_file_that_is_not_a_field_file_is_refused() {
    let env = env();
    assert!(
        FieldReader::open(&env).unwrap().is_none(),
        "no file: no field"
    );
    std::fs::create_dir_all(&env.iox_root).unwrap();
    std::fs::write(path_of(&env), vec![7u8; 200]).unwrap();
    let e = FieldReader::open(&env).unwrap_err();
    assert!(e.to_string().contains("frontier field"), "{e}");
}

/// The reader, counting the answers it gave.
#[derive(Debug)]
struct Counting(FieldReader, AtomicUsize);

impl SharedField for Counting {
    fn nearest(&self, grid: &Grid, tick: u32, d: MapDigest, from: Tile) -> Option<Option<Found>> {
        let a = self.0.nearest(grid, tick, d, from);
        if a.is_some() {
            self.1.fetch_add(1, Ordering::SeqCst);
        }
        a
    }
}

#[test]
fn an_explorer_takes_the_field_of_its_own_map_and_steps_as_without_it() {
    let env = env();
    let params = Params::paper();
    let grid = Arc::new(Grid::open(20, 20, Connectivity::Four));
    let plain = Arc::new(Discs::new(&params));
    let writer = FieldWriter::create(&env, grid.len()).unwrap();
    let counting = Arc::new(Counting(
        FieldReader::open(&env).unwrap().unwrap(),
        0.into(),
    ));
    let shared = sharing(&counting);
    let me = AgentId::hunter(0);
    let mut with = Explorer::hosted(me, grid.clone(), plain.clone(), &params, &shared);
    let mut without = Explorer::new(me, grid.clone(), plain.clone(), &params);
    // A late joiner: its map holds only what it saw since; it must not take the field.
    let late_reader = Arc::new(Counting(
        FieldReader::open(&env).unwrap().unwrap(),
        0.into(),
    ));
    let mut late = Explorer::hosted(
        me,
        grid.clone(),
        plain.clone(),
        &params,
        &sharing(&late_reader),
    );
    let mut world_map = hgmp_model::known_map::KnownMap::new(grid.len(), None);
    let mut digest = MapDigest::default();
    let mut field = FrontierField::default();
    let mut tile = 21;
    for tick in 1..=6 {
        let other = MapShare {
            from: AgentId::gatherer(0),
            tile: 300 + tick,
            target: None,
        };
        let mine = MapShare {
            from: me,
            tile,
            target: None,
        };
        // The world: the board's shares, in board order.
        for s in [mine, other] {
            world_map.see_disc(&grid, plain.of(s.from.role), s.tile, tick);
            digest.add(tick, s.from.role, s.tile);
        }
        field.compute(&grid, &world_map, tick);
        writer.publish(tick, digest, &field);
        let mut steps = Vec::new();
        for e in [&mut with, &mut without] {
            e.sense(tile, tick);
            e.handle_shares(&[mine, other], tick);
            steps.push(e.steps(tile, tick, 1));
        }
        if tick >= 3 {
            late.sense(tile, tick);
            late.handle_shares(&[mine, other], tick);
            assert_eq!(late.steps(tile, tick, 1).len(), 1);
        }
        assert_eq!(steps[0], steps[1], "tick {tick}");
        tile = steps[0][0];
    }
    // `with`'s searches were answered by the field (but where its start was itself a frontier,
    // which the field does not answer), none of `late`'s.
    assert!(counting.1.load(Ordering::SeqCst) >= 4, "{counting:?}");
    assert_eq!(late_reader.1.load(Ordering::SeqCst), 0, "{late_reader:?}");
}

fn sharing(c: &Arc<Counting>) -> Sharing {
    Sharing::new().with_field(c.clone())
}
