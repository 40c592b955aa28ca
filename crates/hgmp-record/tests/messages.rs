//! Messages of an imperfect network (SPEC section 12) in the drawings: lines while a message is
//! on its way, marks for lost and out-of-range ones, nothing new on a perfect network.

use hgmp_model::comms::Fate;
use hgmp_model::link::Sent;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use hgmp_model::world::World;
use hgmp_record::capture::{Recorder, header};
use hgmp_record::draw::{self, Style, canvas as c};
use hgmp_record::format::{AgentRef, EventRec, RoleRec};
use hgmp_record::{Recording, Writer, crc32};
use std::path::Path;

fn params(extra: &[&str]) -> Params {
    let mut o: Vec<String> = [
        "grid.width=24",
        "grid.height=20",
        "tasks.count=8",
        "mission.iterations=120",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    hgmp_config::parse("", Path::new("."), &o).expect("a valid test config")
}

fn record(p: &Params) -> Recording {
    let world = World::new(p).expect("a world");
    let w = Writer::new(Vec::new(), &header(p, world.agents(), "inproc")).expect("a header");
    let mut rec = Recorder::new(w);
    let report = hgmp_engine::run_inproc_observed(p, |w| rec.tick(w)).expect("a mission");
    Recording::read(&rec.finish(p, &report).expect("the end")).expect("readable")
}

/// Latency 2 both ways, loss 0.3.
fn lossy() -> Recording {
    record(&params(&[
        "mission.seed=3",
        "comms.latency_to_hunter=2",
        "comms.latency_to_gatherer=2",
        "comms.loss=0.3",
    ]))
}

/// Every message of the mission, by the re-simulation (independently of the drawing code).
fn all_sent(rec: &Recording) -> Vec<Sent> {
    let mut out = Vec::new();
    hgmp_record::replay::resimulate(rec, |_, agents, f| {
        for a in agents.agents() {
            if let Some(l) = a.link() {
                out.extend(l.sent().iter().filter(|s| s.tick == f.tick));
            }
        }
    })
    .expect("a re-simulation");
    out
}

const SCALE: u32 = 8;

fn style(messages: bool) -> Style {
    Style {
        scale: SCALE,
        messages,
        ..Style::default()
    }
}

/// The pixels of tick `tick`'s PNG, and its width.
fn pixels(rec: &Recording, tick: u32, s: &Style) -> (Vec<u8>, u32) {
    let mut out = Vec::new();
    draw::png(rec, tick, s, &mut out).expect("a png");
    let mut r = png::Decoder::new(std::io::Cursor::new(out))
        .read_info()
        .expect("a png");
    let width = r.info().width;
    let mut px = vec![0; r.output_buffer_size().expect("a size")];
    r.next_frame(&mut px).expect("pixels");
    (px, width)
}

/// The centre, in pixels, of agent `id`'s tile in the frame of `tick`.
fn centre(rec: &Recording, tick: u32, id: AgentId) -> (i64, i64) {
    let role = match id.role {
        Role::Hunter => RoleRec::Hunter,
        Role::Gatherer => RoleRec::Gatherer,
        Role::Generalist => RoleRec::Generalist,
    };
    let i = rec
        .header
        .agents
        .iter()
        .position(|r| {
            *r == AgentRef {
                role,
                index: id.index,
            }
        })
        .expect("an agent");
    let t = rec.frames[tick as usize].agents[i].tile;
    let (left, top) = style(true).origin();
    let k = SCALE as i64;
    (
        left + (t % 24) as i64 * k + k / 2,
        top + (t / 24) as i64 * k + k / 2,
    )
}

fn dist(a: (i64, i64), b: (i64, i64)) -> f64 {
    (((a.0 - b.0).pow(2) + (a.1 - b.1).pow(2)) as f64).sqrt()
}

fn ink_of(s: &Sent) -> u8 {
    if s.to.role == Role::Hunter {
        c::TO_HUNTER
    } else {
        c::TO_GATHERER
    }
}

#[test]
fn a_message_on_its_way_is_a_line_between_sender_and_receiver_until_it_arrives() {
    let rec = lossy();
    let sent = all_sent(&rec);
    let delivered = sent
        .iter()
        .filter(|s| matches!(s.fate, Fate::Deliver { .. }))
        .count();
    assert!(delivered > 0, "the mission delivers messages");
    // Messages sent in tick t and delivered in t + 2 are on their way in frames t and t + 1,
    // between the two agents where they stand in that frame.
    let mut checked = 0;
    for s in &sent {
        let Fate::Deliver { at } = s.fate else {
            continue;
        };
        assert_eq!(at, s.tick + 2);
        for tick in s.tick..at {
            if tick as usize >= rec.frames.len() {
                continue;
            }
            let (a, b) = (centre(&rec, tick, s.from), centre(&rec, tick, s.to));
            if dist(a, b) < 4.0 * SCALE as f64 {
                continue;
            }
            let (px, width) = pixels(&rec, tick, &style(true));
            let ink = ink_of(s);
            // Along the middle of the segment, the line's ink is at most a pixel away.
            let hits = (3..=7)
                .filter(|i| {
                    let f = *i as f64 / 10.0;
                    let x = a.0 as f64 + (b.0 - a.0) as f64 * f;
                    let y = a.1 as f64 + (b.1 - a.1) as f64 * f;
                    (-1..=1).any(|dy| {
                        (-1..=1).any(|dx| {
                            let (x, y) = (x.round() as i64 + dx, y.round() as i64 + dy);
                            px[(y * width as i64 + x) as usize] == ink
                        })
                    })
                })
                .count();
            // A dashed line (to a hunter) has gaps; other lines and markers may cross it.
            assert!(hits >= 2, "tick {tick}: {s:?} is not drawn ({hits} of 5)");
            checked += 1;
        }
        if checked >= 6 {
            break;
        }
    }
    assert!(checked >= 2, "too few messages between distant agents");
    // With no message on its way (and none lost) in a frame, nothing of them is drawn.
    let quiet = (0..rec.frames.len() as u32)
        .find(|&t| {
            !sent.iter().any(|s| match s.fate {
                Fate::Deliver { at } => s.tick <= t && t < at,
                _ => s.tick == t,
            })
        })
        .expect("a tick without messages");
    let (px, width) = pixels(&rec, quiet, &style(true));
    let legend = ((draw::LEGEND + draw::LEGEND_MESSAGES) * width) as usize;
    let grid = &px[..px.len() - legend];
    assert!(!grid.contains(&c::TO_HUNTER) && !grid.contains(&c::TO_GATHERER));
    // ... while the legend's row shows both.
    assert!(px[px.len() - legend..].contains(&c::TO_HUNTER));
    assert!(px[px.len() - legend..].contains(&c::TO_GATHERER));
}

/// Pixels of `ink` in the grid area within `r` pixels of `p` that the drawing without messages
/// does not have.
fn new_ink_near(rec: &Recording, tick: u32, ink: u8, p: (i64, i64), r: f64) -> usize {
    let (with, width) = pixels(rec, tick, &style(true));
    let (without, _) = pixels(rec, tick, &style(false));
    let grid_end = without.len() - (draw::LEGEND as usize * width as usize);
    (0..grid_end)
        .filter(|&i| with[i] == ink && without[i] != ink)
        .filter(|&i| {
            let q = ((i % width as usize) as i64, (i / width as usize) as i64);
            dist(p, q) <= r
        })
        .count()
}

#[test]
fn lost_and_out_of_range_messages_are_marked_in_the_tick_they_were_sent() {
    let reach = 3.0 * SCALE as f64 + SCALE as f64;
    let rec = lossy();
    let sent = all_sent(&rec);
    let lost: Vec<&Sent> = sent.iter().filter(|s| s.fate == Fate::Lost).collect();
    assert!(!lost.is_empty(), "loss 0.3 loses messages");
    for s in lost.iter().take(3) {
        let a = centre(&rec, s.tick, s.from);
        // The cross is black; the stub is in the direction's colour.
        assert!(
            new_ink_near(&rec, s.tick, c::BLACK, a, reach) > 4,
            "no mark for {s:?}"
        );
        assert!(new_ink_near(&rec, s.tick, ink_of(s), a, reach) > 0);
    }
    let rec = record(&params(&[
        "mission.seed=5",
        "comms.latency_to_hunter=1",
        "comms.range=6",
    ]));
    let sent = all_sent(&rec);
    let far: Vec<&Sent> = sent.iter().filter(|s| s.fate == Fate::OutOfRange).collect();
    assert!(!far.is_empty(), "range 6 leaves messages out of range");
    for s in far.iter().take(3) {
        let a = centre(&rec, s.tick, s.from);
        assert!(
            new_ink_near(&rec, s.tick, c::BLACK, a, reach) > 4,
            "no mark for {s:?}"
        );
    }
}

#[test]
fn a_perfect_network_draws_what_it_always_did() {
    let rec = record(&params(&["mission.seed=3", "grid.obstacles=0.15"]));
    let s = Style {
        every: 3,
        scale: 5,
        ..Style::default()
    };
    assert!(!s.shows_messages(&rec));
    let mut gif = Vec::new();
    draw::gif(&rec, &s, &mut gif).expect("a gif");
    let mut png = Vec::new();
    draw::png(&rec, 40, &s, &mut png).expect("a png");
    // The bytes drawn before messages were (commit 9f6f01f): a change of the drawing of
    // missions without messages must update these on purpose.
    assert_eq!((gif.len(), crc32(&gif)), GIF_BEFORE);
    assert_eq!((png.len(), crc32(&png)), PNG_BEFORE);
    let mut off = Vec::new();
    draw::gif(
        &rec,
        &Style {
            messages: false,
            ..s
        },
        &mut off,
    )
    .expect("a gif");
    assert_eq!(gif, off);
}

#[test]
fn the_gif_of_an_imperfect_network_has_the_messages_row_and_every_frame() {
    let rec = lossy();
    let s = Style {
        every: 4,
        scale: 4,
        ..Style::default()
    };
    assert!(s.shows_messages(&rec));
    let mut out = Vec::new();
    let n = draw::gif(&rec, &s, &mut out).expect("a gif");
    assert_eq!(n, 120u32.div_ceil(4));
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(&out[..]).expect("a decodable gif");
    let (w, h) = s.size(24, 20);
    assert_eq!(s.size_of(&rec), (w, h + draw::LEGEND_MESSAGES));
    assert_eq!((d.width() as u32, d.height() as u32), s.size_of(&rec));
    let mut frames = 0;
    let mut with_lines = 0;
    while let Some(f) = d.read_next_frame().expect("a frame") {
        frames += 1;
        let grid = &f.buffer[..(w * (h - draw::LEGEND)) as usize];
        if grid.contains(&c::TO_HUNTER) || grid.contains(&c::TO_GATHERER) {
            with_lines += 1;
        }
    }
    assert_eq!(frames, n);
    assert!(with_lines > 0, "no frame shows a message");
}

#[test]
fn no_message_is_drawn_from_where_the_resimulation_cannot_follow() {
    let rec = lossy();
    let sent = all_sent(&rec);
    // A tick with a message on its way; say (in the frame only: the digest is untouched, so the
    // drawing goes on) what a re-simulation cannot play again from there: a loss in a
    // recording of format 3 (which does not say where in the tick), or a missed deadline.
    let t = sent
        .iter()
        .find_map(|s| match s.fate {
            Fate::Deliver { at } if s.tick > 5 && (at as usize) < rec.frames.len() => Some(s.tick),
            _ => None,
        })
        .expect("a message on its way");
    let (before, width) = pixels(&rec, t, &style(true));
    let legend = ((draw::LEGEND + draw::LEGEND_MESSAGES) * width) as usize;
    let grid = |px: &[u8]| px[..px.len() - legend].to_vec();
    let drawn = |px: &[u8]| {
        grid(px)
            .iter()
            .any(|&p| p == c::TO_HUNTER || p == c::TO_GATHERER)
    };
    assert!(drawn(&before));
    let mut old = rec.clone();
    old.header.format_version = 3;
    old.frames[t as usize].lost = vec![0];
    let mut missed = rec.clone();
    missed.frames[t as usize]
        .events
        .push(EventRec::Missed { slot: 0, phase: 2 });
    for edited in [&old, &missed] {
        assert_eq!(draw::messages::Messages::new(edited).stop(), Some(t));
        assert!(!drawn(&pixels(edited, t, &style(true)).0));
    }
}

const GIF_BEFORE: (usize, u32) = (207324, 0xa30d6be9);
const PNG_BEFORE: (usize, u32) = (4610, 0xddfdcf11);

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]
    /// Frames edited where the digest does not see it (agents anywhere on the grid, on one
    /// tile, lost): the drawing of messages never panics.
    #[test]
    fn edited_frames_never_make_the_drawing_panic(
        tick in 0u32..60,
        tiles in proptest::collection::vec(0u32..480, 6),
        lost in proptest::option::of(0usize..60),
    ) {
        let mut rec = lossy();
        for f in rec.frames.iter_mut().take(tick as usize + 1) {
            for (a, t) in f.agents.iter_mut().zip(&tiles) {
                a.tile = *t;
            }
        }
        if let Some(l) = lost {
            rec.frames[l].lost = vec![1];
        }
        // The tick is in the recording and the picture is small: both drawings are made, the
        // PNG of the canvas's size.
        let (px, width) = pixels(&rec, tick, &style(true));
        let (w, h) = style(true).size_of(&rec);
        proptest::prop_assert_eq!(width, w);
        proptest::prop_assert_eq!(px.len() % (w * h) as usize, 0, "{} bytes", px.len());
        proptest::prop_assert!(!px.is_empty());
        let s = Style { every: 9, scale: 1, ..Style::default() };
        let frames = draw::gif(&rec, &s, &mut Vec::new());
        proptest::prop_assert!(matches!(frames, Ok(14)), "{frames:?}");
    }
}
