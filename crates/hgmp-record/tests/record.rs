//! Recordings of in-process missions: written while the mission runs, read back, verified by
//! re-simulation; cut short, corrupted and fuzzed files; the GIF and PNG drawings.

use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::World;
use hgmp_record::capture::{Recorder, header};
use hgmp_record::draw::{self, Style};
use hgmp_record::{RecordError, Recording, Writer, crc32};
use proptest::prelude::*;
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

/// Record a mission in process; the bytes, the report and the `--digests` lines.
fn record(p: &Params) -> (Vec<u8>, Report, String) {
    let world = World::new(p).expect("a world");
    let w = Writer::new(Vec::new(), &header(p, world.agents(), "inproc")).expect("a header");
    let mut rec = Recorder::new(w);
    let mut digests = String::new();
    let report = hgmp_engine::run_inproc_observed(p, |w| {
        rec.tick(w);
        digests.push_str(&hgmp_engine::digest_line(w));
    })
    .expect("a mission");
    (rec.finish(p, &report).expect("the end"), report, digests)
}

fn configs() -> Vec<Params> {
    let mut out = Vec::new();
    for seed in [0u64, 1, 7] {
        out.push(params(&[&format!("mission.seed={seed}")]));
    }
    out.push(params(&[
        "mission.seed=3",
        "grid.obstacles=0.2",
        "gatherer.queue=10",
    ]));
    out.push(params(&[
        "mission.seed=4",
        "scheme=\"single-type\"",
        "agents.generalists=5",
    ]));
    out.push(params(&[
        "mission.seed=5",
        "mission.perpetual=false",
        "grid.connectivity=8",
        "auction.price=\"first\"",
    ]));
    out
}

#[test]
fn recordings_read_back_and_verify_for_several_seeds_and_configs() {
    for p in configs() {
        let (bytes, report, digests) = record(&p);
        let rec = Recording::read(&bytes).expect("a readable recording");
        assert_eq!(rec.params, p, "the header gives back the configuration");
        assert_eq!(rec.header.seed, p.seed);
        assert_eq!(rec.frames.len() as u32, report.mission.ticks);
        assert!(rec.cut_short.is_none(), "{:?}", rec.cut_short);
        let end = rec.end.as_ref().expect("an end record");
        assert_eq!(end.report_json, hgmp_engine::output::to_json(&p, &report));
        // The recorded digests are the ones `--digests` writes.
        let recorded: String = rec
            .frames
            .iter()
            .map(|f| format!("{} {:016x}\n", f.tick, f.digest))
            .collect();
        assert_eq!(recorded, digests);
        let last = rec.frames.last().expect("frames");
        assert_eq!(last.gathered_total, report.mission.gathered);
        assert_eq!(last.agreements_total, report.mission.agreements);
        let v = hgmp_record::replay::verify(&rec).expect("a replay");
        assert!(v.ok(), "{v:?}");
        assert_eq!(v.ticks, report.mission.ticks);
        assert_eq!(v.report_matches, Some(true));
    }
}

#[test]
fn frames_hold_the_mission_events() {
    let p = params(&["mission.seed=2", "mission.iterations=300"]);
    let (bytes, report, _) = record(&p);
    let rec = Recording::read(&bytes).expect("readable");
    let agreements: usize = rec.frames.iter().map(|f| f.agreements.len()).sum();
    let gathered: usize = rec.frames.iter().map(|f| f.gathered.len()).sum();
    let spawned: usize = rec.frames.iter().map(|f| f.spawned.len()).sum();
    assert!(agreements > 0 && gathered > 0, "a mission with some trade");
    assert_eq!(agreements as u32, report.mission.agreements);
    assert_eq!(gathered as u32, report.mission.gathered);
    assert_eq!(spawned as u32, report.mission.tasks_spawned);
    for f in &rec.frames {
        // Perpetual: always `tasks.count` tasks; shares sum to 1.
        assert_eq!(f.tasks.len() as u32, p.tasks);
        for a in &f.agreements {
            assert!((a.share_hunter + a.share_gatherer - 1.0).abs() < 1e-9);
        }
        for b in &f.board {
            assert!(f.tasks.iter().any(|t| t.id == b.task));
        }
    }
}

#[test]
fn a_recording_cut_short_reads_up_to_its_last_complete_frame() {
    let p = params(&["mission.seed=1"]);
    let (bytes, _, _) = record(&p);
    let full = Recording::read(&bytes).expect("readable");
    // Offsets where each record ends, from a scan of the length fields.
    let mut ends = Vec::new();
    let mut pos = 12;
    while pos < bytes.len() {
        let len = u32::from_le_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
        pos += 8 + len;
        ends.push(pos);
    }
    // ends[0]: the header; ends[k]: frame k - 1.
    for k in [1usize, 2, 50, 119] {
        for cut in [ends[k], ends[k] + 3, ends[k] + 9, ends[k + 1] - 1] {
            let rec = Recording::read(&bytes[..cut]).expect("a cut recording still reads");
            assert_eq!(rec.frames.len(), k, "cut at byte {cut}");
            assert_eq!(rec.frames[..], full.frames[..k]);
            assert!(rec.end.is_none());
            let why = rec.cut_short.as_deref().expect("says it was cut short");
            assert!(why.contains(&format!("after {k}")), "{why}");
            let v = hgmp_record::replay::verify(&rec).expect("a replay of the prefix");
            assert!(v.ok() && v.ticks as usize == k, "{v:?}");
            assert_eq!(v.report_matches, None);
        }
    }
    // Inside the header there is nothing to read.
    for cut in [0, 5, 8, 11, 12, 20, ends[0] - 1] {
        assert!(Recording::read(&bytes[..cut]).is_err(), "cut at {cut}");
    }
}

#[test]
fn corrupted_recordings_give_errors_that_say_where() {
    let p = params(&["mission.seed=0"]);
    let (bytes, _, _) = record(&p);
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(matches!(
        Recording::read(&b),
        Err(RecordError::NotARecording)
    ));
    let mut b = bytes.clone();
    b[8] = 9;
    let e = Recording::read(&b).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "recording format version 9; this hgmp reads versions 2 to {}",
            hgmp_record::FORMAT_VERSION
        )
    );
    // A flipped bit in the middle of the file: the checksum of that record.
    let mut b = bytes.clone();
    let at = b.len() / 2;
    b[at] ^= 0x10;
    let e = Recording::read(&b).unwrap_err().to_string();
    assert!(e.contains("corrupt") && e.contains("byte"), "{e}");
    // A record whose checksum is right but whose content is not postcard of a frame.
    let hl = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut b = bytes[..12 + 8 + hl].to_vec();
    let junk = [7u8, 1, 2, 3];
    b.extend_from_slice(&(junk.len() as u32).to_le_bytes());
    b.extend_from_slice(&crc32(&junk).to_le_bytes());
    b.extend_from_slice(&junk);
    let e = Recording::read(&b).unwrap_err().to_string();
    assert!(e.starts_with("record 1 at byte"), "{e}");
    // A frame out of order: frame 0 twice.
    let f0_len = u32::from_le_bytes(bytes[20 + hl..24 + hl].try_into().unwrap()) as usize;
    let f0 = bytes[20 + hl..28 + hl + f0_len].to_vec();
    let mut b = bytes[..28 + hl + f0_len].to_vec();
    b.extend_from_slice(&f0);
    let e = Recording::read(&b).unwrap_err().to_string();
    assert!(e.contains("frame of tick 0 where tick 1 was due"), "{e}");
    // A length field beyond the limit.
    let mut b = bytes[..20 + hl].to_vec();
    b.extend_from_slice(&u32::MAX.to_le_bytes());
    b.extend_from_slice(&[0; 8]);
    let e = Recording::read(&b).unwrap_err().to_string();
    assert!(e.contains("above the limit"), "{e}");
}

/// The recording with `edit` applied to its frames, every record written (and checksummed)
/// anew: a file that reads as sound.
fn edited(bytes: &[u8], edit: impl Fn(&mut Vec<hgmp_record::Frame>)) -> Recording {
    let rec = Recording::read(bytes).expect("a recording");
    let mut frames = rec.frames.clone();
    edit(&mut frames);
    let mut w = Writer::new(Vec::new(), &rec.header).expect("a header");
    for f in &frames {
        w.frame(f).expect("a frame");
    }
    let out = w.end(rec.end.as_ref().expect("an end")).expect("the end");
    Recording::read(&out).expect("an edited recording reads as sound")
}

/// `--verify` compares every field of every frame with the re-simulation, not only the
/// digests: an edited frame whose digest (and checksum) is right is found, by tick and field.
#[test]
fn verify_finds_an_edited_frame_whose_digest_is_right() {
    let p = params(&["mission.seed=2"]);
    let (bytes, _, _) = record(&p);
    let tiles = p.grid_width * p.grid_height;
    let rec = edited(&bytes, |f| {
        f[5].agents[1].tile = (f[5].agents[1].tile + 1) % tiles
    });
    let recorded = rec.frames[5].agents[1].tile;
    let v = hgmp_record::replay::verify(&rec).expect("a replay");
    let m = v.first_mismatch.expect("the edited tile is found");
    assert_eq!(m.tick, 5);
    assert_eq!(m.recorded, m.replayed, "the digest itself was left right");
    assert!(
        m.what.starts_with(&format!(
            "agents[1].tile: recorded {recorded}, re-simulated "
        )),
        "{}",
        m.what
    );

    let rec = edited(&bytes, |f| f[70].eta_t += 0.5);
    let m = hgmp_record::replay::verify(&rec)
        .expect("a replay")
        .first_mismatch
        .expect("the edited eta_t is found");
    assert_eq!(m.tick, 70);
    assert!(m.what.starts_with("eta_t: recorded "), "{}", m.what);
}

/// `Recording::read_file` reads a regular file of at most 4 GiB, checked before it reads.
#[test]
fn recordings_that_are_not_files_or_too_big_are_refused() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let big = dir.path().join("big.hgr");
    std::fs::File::create(&big)
        .expect("create")
        .set_len((4 << 30) + 1)
        .expect("a sparse file");
    let mut cases = vec![
        (big, "it has 4294967297 bytes; "),
        (dir.path().to_owned(), "it is a directory; "),
    ];
    for dev in ["/dev/zero", "/dev/urandom"] {
        if Path::new(dev).exists() {
            cases.push((dev.into(), "it is a character device; "));
        }
    }
    for (path, says) in cases {
        let e = Recording::read_file(&path)
            .expect_err("refused")
            .to_string();
        assert_eq!(
            e,
            format!(
                "reading {}: {says}a recording must be a regular file of at most 4 GiB \
                 (4294967296 bytes)",
                path.display()
            )
        );
    }
}

/// Re-checksum every record after a mutation, so that the decoder and the checks behind the
/// checksum see the damage too.
fn rechecksum(b: &mut [u8]) {
    let mut pos = 12;
    while pos + 8 <= b.len() {
        let len = u32::from_le_bytes(b[pos..pos + 4].try_into().unwrap()) as usize;
        let Some(payload) = b.get(pos + 8..pos + 8 + len) else {
            return;
        };
        let c = crc32(payload);
        b[pos + 4..pos + 8].copy_from_slice(&c.to_le_bytes());
        pos += 8 + len;
    }
}

fn sample() -> &'static [u8] {
    use std::sync::OnceLock;
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| record(&params(&["mission.seed=9", "mission.iterations=25"])).0)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    /// Mutated and truncated recordings: the reader answers Ok or Err, never panics; whatever it
    /// accepts can be replayed without a panic, and a replay that finds no mismatch has checked
    /// every frame and passed only the sample's own.
    #[test]
    fn the_reader_never_panics(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in any::<prop::sample::Index>(),
        fix_crc in any::<bool>(),
        truncate in any::<bool>(),
    ) {
        let mut b = sample().to_vec();
        for (i, v) in &edits {
            let at = i.index(b.len());
            b[at] = *v;
        }
        if fix_crc {
            rechecksum(&mut b);
        }
        if truncate {
            b.truncate(cut.index(b.len() + 1));
        }
        let read = Recording::read(&b);
        let original = Recording::read(sample()).expect("the sample reads");
        if b == sample() {
            let v = hgmp_record::replay::verify(read.as_ref().expect("the sample reads"));
            prop_assert!(v.as_ref().is_ok_and(|v| v.ok() && v.report_matches == Some(true)), "{v:?}");
        }
        if let Ok(rec) = read
            && let Ok(v) = hgmp_record::replay::verify(&rec)
        {
            // A clean verification has compared every frame, and random damage cannot make a
            // different mission consistent: what it passes is the sample's frames, cut short.
            prop_assert!(v.first_mismatch.is_some() || v.ticks as usize >= rec.frames.len(), "{v:?}");
            if v.first_mismatch.is_none() {
                prop_assert!(rec.frames.len() <= original.frames.len());
                prop_assert!(rec.frames[..] == original.frames[..rec.frames.len()]);
            }
        }
    }
}

#[test]
fn the_gif_has_one_frame_per_k_ticks_and_the_grid_size() {
    let p = params(&["mission.seed=3", "grid.obstacles=0.15"]);
    let (bytes, _, _) = record(&p);
    let rec = Recording::read(&bytes).expect("readable");
    for (every, scale) in [(10u32, 4u32), (7, 3), (1, 1)] {
        let style = Style {
            every,
            scale,
            ..Style::default()
        };
        let mut out = Vec::new();
        let n = draw::gif(&rec, &style, &mut out).expect("a gif");
        assert_eq!(n, 120u32.div_ceil(every));
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(&out[..]).expect("a decodable gif");
        let m = style.margin();
        assert_eq!(
            (d.width() as u32, d.height() as u32),
            (
                (24 * scale + 2 * m).max(draw::MIN_WIDTH),
                draw::CAPTION + 20 * scale + 2 * m + draw::LEGEND
            )
        );
        let mut frames = 0;
        while d.read_next_frame().expect("a frame").is_some() {
            frames += 1;
        }
        assert_eq!(frames, n);
    }
}

#[test]
fn a_png_of_one_tick_shows_the_map_agents_and_caption() {
    let p = params(&["mission.seed=3", "grid.obstacles=0.15"]);
    let (bytes, _, _) = record(&p);
    let rec = Recording::read(&bytes).expect("readable");
    let style = Style {
        scale: 8,
        ..Style::default()
    };
    let mut out = Vec::new();
    draw::png(&rec, 8, &style, &mut out).expect("a png");
    let d = png::Decoder::new(std::io::Cursor::new(&out));
    let mut r = d.read_info().expect("a decodable png");
    let (width, height) = style.size(24, 20);
    assert_eq!((r.info().width, r.info().height), (width, height));
    assert_eq!(
        width,
        draw::MIN_WIDTH,
        "narrow grids get the legend's width"
    );
    let mut px = vec![0; r.output_buffer_size().expect("a size")];
    r.next_frame(&mut px).expect("pixels");
    use hgmp_record::draw::canvas as c;
    let count = |ink: u8| px.iter().filter(|&&p| p == ink).count();
    for (ink, what) in [
        (c::BLACK, "obstacles"),
        (c::EXPLORED, "explored tiles"),
        (c::FRONTIER, "frontier"),
        (c::HUNTER, "hunters"),
        (c::GATHERER, "gatherers"),
        (c::HIDDEN, "hidden tasks"),
    ] {
        assert!(count(ink) > 0, "no {what} drawn");
    }
    // The caption band has text in it.
    let caption_dark = px[..(width * draw::CAPTION) as usize]
        .iter()
        .filter(|&&p| p >= 18)
        .count();
    assert!(caption_dark > 50, "the caption is empty");
    // The legend strip: a swatch of every colour, and its names.
    let legend = &px[(width * (height - draw::LEGEND)) as usize..];
    for ink in [
        c::UNKNOWN,
        c::EXPLORED,
        c::FRONTIER,
        c::BLACK,
        c::HIDDEN,
        c::HELD,
        c::ASSIGNED,
        c::HUNTER,
        c::GATHERER,
        c::GENERALIST,
        c::LOST,
    ] {
        assert!(
            legend.contains(&ink),
            "no swatch of ink {ink} in the legend"
        );
    }
    assert!(
        legend.iter().filter(|&&p| p >= 18).count() > 300,
        "the legend has no names"
    );
    // Agents start on the border: their markers reach into the margin, whole, not clipped.
    let (left, top) = style.origin();
    let margin_ink = (top as u32..height - draw::LEGEND)
        .flat_map(|y| (0..left as u32).map(move |x| (x, y)))
        .map(|(x, y)| px[(y * width + x) as usize])
        .filter(|&p| p == c::HUNTER || p == c::GATHERER)
        .count();
    let frame = &rec.frames[8];
    if frame.agents.iter().any(|a| a.tile % 24 == 0) {
        assert!(margin_ink > 0, "an agent on the left border was clipped");
    }
    assert!(draw::png(&rec, 500, &style, &mut Vec::new()).is_err());
}

#[test]
fn planned_paths_and_waiting_lines_are_drawn() {
    use hgmp_record::draw::canvas as c;
    use hgmp_record::format::TaskStateRec;
    let p = params(&[
        "mission.seed=2",
        "mission.iterations=300",
        "gatherer.queue=4",
    ]);
    let (bytes, _, _) = record(&p);
    let rec = Recording::read(&bytes).expect("readable");
    let style = Style {
        scale: 8,
        ..Style::default()
    };
    let pixels = |tick: u32| {
        let mut out = Vec::new();
        draw::png(&rec, tick, &style, &mut out).expect("a png");
        let mut r = png::Decoder::new(std::io::Cursor::new(out))
            .read_info()
            .expect("a png");
        let mut px = vec![0; r.output_buffer_size().expect("a size")];
        r.next_frame(&mut px).expect("pixels");
        px
    };
    let marker =
        |ink: u8| (2 * (8 / 2) + 1) * (2 * (8 / 2) + 1) * if ink == c::GATHERER { 2 } else { 0 };
    // A tick where a gatherer has a task to go to far from where it stands.
    let busy = rec
        .frames
        .iter()
        .find(|f| {
            f.tasks.iter().any(|t| match t.state {
                TaskStateRec::Assigned(s) => {
                    let g = f.agents[s as usize].tile;
                    let (gx, gy) = (g % 24, g / 24);
                    let (tx, ty) = (t.tile % 24, t.tile / 24);
                    gx.abs_diff(tx) + gy.abs_diff(ty) > 4
                }
                _ => false,
            })
        })
        .expect("a gatherer on its way");
    let px = pixels(busy.tick);
    let green = px.iter().filter(|&&p| p == c::GATHERER).count();
    assert!(
        green > marker(c::GATHERER),
        "no planned path at tick {}",
        busy.tick
    );
    // A tick where a hunter waits with its task away from its own tile.
    let waiting = rec
        .frames
        .iter()
        .find(|f| {
            f.agents.iter().take(p.hunters as usize).any(|a| {
                a.holding
                    .is_some_and(|t| f.tasks.iter().any(|x| x.id == t && x.tile != a.tile))
            })
        })
        .expect("a waiting hunter");
    let px = pixels(waiting.tick);
    // Each held task is a 5x5 square at scale 8; the lines add more orange pixels.
    let held = waiting
        .tasks
        .iter()
        .filter(|t| matches!(t.state, TaskStateRec::Held(_)))
        .count();
    let orange = px.iter().filter(|&&p| p == c::HELD).count();
    assert!(
        orange > held * 25,
        "no line from a waiting hunter at tick {}",
        waiting.tick
    );
}
