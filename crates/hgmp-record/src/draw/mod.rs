//! Pictures of a recorded mission: an animated GIF of every K-th tick, or one tick as a PNG.
//! What moves (agents, tasks, the board) comes from the recorded frames; what only the agents
//! know (the team's explored map and frontier, the gatherers' planned paths) comes from a
//! re-simulation run alongside, checked against the recording's digest at every tick.
//!
//! Colours (palette in `canvas.rs`): unknown tiles dark grey, explored light grey, frontier sky
//! blue, obstacles black; hidden tasks vermillion, held orange, assigned reddish purple; hunters
//! blue discs, gatherers bluish-green squares with their planned path in the same colour,
//! generalists yellow; an orange line from each waiting hunter to its task; lost agents grey.
//! Held tasks also have a black outline, so that they differ from hidden ones in shape too (at
//! scale 1 a task is 3 pixels wide). A white margin round the grid keeps the markers of agents
//! on the border whole, and a legend strip under it names every colour.
//!
//! On an imperfect network (SPEC section 12) the negotiation's messages are drawn too, from the
//! re-simulation: see [`messages`] for which frames show which. A perfect network's pictures
//! are what they always were, byte for byte (same palette, same size, same pixels).

pub mod canvas;
pub mod messages;

use crate::error::RecordError;
use crate::format::{Frame, RoleRec, TaskStateRec};
use crate::reader::Recording;
use crate::replay::resimulate_in;
use canvas::{Canvas, Ink};
use hgmp_engine::alloc::Registry;
use hgmp_engine::host::Agent;
use hgmp_engine::inproc::InProc;
use hgmp_model::distance::Distances;
use hgmp_model::grid::{Grid, Tile};
use hgmp_model::world::World;
use messages::{Geometry, Messages};
use std::io::Write;

/// Height of the caption band above the grid, in pixels.
pub const CAPTION: u32 = 20;

/// Height of the legend strip under the grid, and the narrowest picture that holds it.
pub const LEGEND: u32 = 34;
pub const MIN_WIDTH: u32 = 564;
/// The legend's extra row when messages are drawn.
pub const LEGEND_MESSAGES: u32 = 16;

/// The legend: each colour (or mark) and what it stands for, in two rows.
const KEY: [(Ink, &str); 12] = [
    (canvas::UNKNOWN, "unknown"),
    (canvas::EXPLORED, "explored"),
    (canvas::FRONTIER, "frontier"),
    (canvas::BLACK, "obstacle"),
    (canvas::HIDDEN, "hidden task"),
    (canvas::HELD, "held task"),
    (canvas::ASSIGNED, "assigned task"),
    (canvas::HUNTER, "hunter"),
    (canvas::GATHERER, "gatherer, path"),
    (canvas::GENERALIST, "generalist"),
    (canvas::LOST, "lost agent"),
    (canvas::HELD, "waiting line"),
];

/// How to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Pixels per tile (1..=32).
    pub scale: u32,
    /// GIF: one frame every `every` ticks (1..).
    pub every: u32,
    /// GIF: hundredths of a second per frame.
    pub delay_cs: u16,
    /// Draw the negotiation's messages when the network is imperfect (a perfect network has
    /// none to draw).
    pub messages: bool,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            scale: 6,
            every: 10,
            delay_cs: 8,
            messages: true,
        }
    }
}

impl Style {
    fn check(&self) -> Result<(), RecordError> {
        if !(1..=32).contains(&self.scale) {
            return Err(RecordError::Draw(format!(
                "scale {} is outside 1..=32",
                self.scale
            )));
        }
        if self.every == 0 {
            return Err(RecordError::Draw("every must be at least 1".into()));
        }
        Ok(())
    }

    /// The white margin round the grid: room for the markers of agents on its border.
    pub fn margin(&self) -> u32 {
        self.scale / 2 + 2
    }

    /// The picture's size for a `w` x `h` grid: caption, margin, grid, margin, legend (without
    /// the row of messages: see [`Style::size_of`]).
    pub fn size(&self, w: u32, h: u32) -> (u32, u32) {
        let m = self.margin();
        (
            (w * self.scale + 2 * m).max(MIN_WIDTH),
            CAPTION + h * self.scale + 2 * m + LEGEND,
        )
    }

    /// Whether pictures of `rec` show messages: asked for, and an imperfect network.
    pub fn shows_messages(&self, rec: &Recording) -> bool {
        self.messages && !rec.params.comms.is_perfect()
    }

    /// The size of the pictures of `rec`: [`Style::size`], and the legend's row of messages if
    /// they are drawn.
    pub fn size_of(&self, rec: &Recording) -> (u32, u32) {
        let (w, h) = self.size(rec.params.grid_width, rec.params.grid_height);
        (w, h + self.legend_extra(rec))
    }

    fn legend_extra(&self, rec: &Recording) -> u32 {
        if self.shows_messages(rec) {
            LEGEND_MESSAGES
        } else {
            0
        }
    }

    /// Where the grid's top left tile starts.
    pub fn origin(&self) -> (i64, i64) {
        let m = self.margin() as i64;
        (m, CAPTION as i64 + m)
    }
}

/// The gatherers' planned paths after a tick: from each gatherer's tile through its plan.
fn planned_paths(world: &World, agents: &InProc, dist: &mut Distances) -> Vec<Vec<Tile>> {
    let grid = world.grid();
    let mut goals = Vec::new();
    let mut out = Vec::new();
    for a in agents.agents() {
        let Agent::Gatherer(g) = a else { continue };
        let Some(mut cur) = world.position(a.id()) else {
            continue;
        };
        let mut path = vec![cur];
        for e in g.plan() {
            let live = world
                .tasks()
                .get(e.task as usize)
                .is_some_and(|t| t.state != hgmp_model::world::TaskState::Gathered);
            if !live {
                continue;
            }
            goals.push(e.tile);
            // Bounded: a shortest path never has more steps than the grid has tiles.
            for _ in 0..grid.len() {
                match dist.step_toward(grid, cur, e.tile) {
                    Some(n) => {
                        cur = n;
                        path.push(n);
                    }
                    None => break,
                }
            }
        }
        out.push(path);
    }
    // The cache keeps only the fields of current goals.
    dist.retain(|t| goals.contains(&t));
    out
}

/// Draw one tick: `world` is the re-simulation after that tick, `f` the recorded frame, `msgs`
/// the messages of this tick's frame (none: not drawn).
fn scene(
    rec: &Recording,
    world: &World,
    paths: &[Vec<Tile>],
    msgs: Option<&Messages>,
    f: &Frame,
    s: &Style,
) -> Canvas {
    let grid: &Grid = world.grid();
    let k = s.scale as i64;
    let (cw, ch) = s.size_of(rec);
    let mut c = Canvas::new(cw, ch, canvas::WHITE);
    let (left, top) = s.origin();
    draw_tiles(&mut c, world, (left, top), k);
    let centre = |t: Tile| {
        let (x, y) = grid.xy(t);
        (left + x as i64 * k + k / 2, top + y as i64 * k + k / 2)
    };
    for p in paths {
        for pair in p.windows(2) {
            c.line(centre(pair[0]), centre(pair[1]), canvas::GATHERER);
        }
    }
    let task_r = (k / 3).max(1);
    for t in &f.tasks {
        let ink = match t.state {
            TaskStateRec::Hidden => canvas::HIDDEN,
            TaskStateRec::Held(_) => canvas::HELD,
            TaskStateRec::Assigned(_) => canvas::ASSIGNED,
        };
        let (x, y) = centre(t.tile);
        if ink == canvas::HELD {
            // An outline: held and hidden differ in shape, not only in hue.
            let o = task_r + 1;
            c.rect(x - o, y - o, 2 * o + 1, 2 * o + 1, canvas::BLACK);
        }
        c.rect(x - task_r, y - task_r, 2 * task_r + 1, 2 * task_r + 1, ink);
    }
    let marker = (k / 2).max(2);
    for (a, r) in f.agents.iter().zip(&rec.header.agents) {
        if let (Some(task), RoleRec::Hunter) = (a.holding, r.role)
            && let Some(t) = f.tasks.iter().find(|t| t.id == task)
        {
            c.line(centre(a.tile), centre(t.tile), canvas::HELD);
        }
    }
    let geo = Geometry::new(left, top, grid.width(), s.scale);
    if let Some(m) = msgs {
        m.draw_lines(&mut c, rec, f, &geo);
    }
    draw_agents(&mut c, rec, f, &centre, marker);
    if let Some(m) = msgs {
        m.draw_marks(&mut c, rec, f, &geo);
    }
    let eta = if f.eta_t.is_finite() {
        format!("{:.4}", f.eta_t)
    } else {
        "-".into()
    };
    c.text(
        4,
        3,
        14.0,
        &format!(
            "tick {} of {}   gathered {}   eta_t {eta}",
            f.tick, rec.params.iterations, f.gathered_total
        ),
    );
    let y0 = ch - LEGEND - s.legend_extra(rec);
    legend(&mut c, y0);
    if let Some(m) = msgs {
        messages::legend_row(&mut c, y0 as i64 + 3 + 2 * 16, m.count());
    }
    c
}

/// Every tile of the map: walls, the team's frontier, explored and unknown ground.
fn draw_tiles(c: &mut Canvas, world: &World, (left, top): (i64, i64), k: i64) {
    let grid: &Grid = world.grid();
    let known = world.known();
    let tick = world.tick().saturating_sub(1);
    for t in 0..grid.len() as Tile {
        let ink = if !grid.is_free(t) {
            canvas::BLACK
        } else if known.is_frontier(grid, t, tick) {
            canvas::FRONTIER
        } else if known.is_known(t, tick) {
            canvas::EXPLORED
        } else {
            canvas::UNKNOWN
        };
        let (x, y) = grid.xy(t);
        c.rect(left + x as i64 * k, top + y as i64 * k, k, k, ink);
    }
}

/// The agents' markers: hunters as discs, the others as squares, the lost in their own ink.
fn draw_agents(
    c: &mut Canvas,
    rec: &Recording,
    f: &Frame,
    centre: &impl Fn(Tile) -> (i64, i64),
    marker: i64,
) {
    for (a, r) in f.agents.iter().zip(&rec.header.agents) {
        let (x, y) = centre(a.tile);
        let ink: Ink = match (a.alive, r.role) {
            (false, _) => canvas::LOST,
            (_, RoleRec::Hunter) => canvas::HUNTER,
            (_, RoleRec::Gatherer) => canvas::GATHERER,
            (_, RoleRec::Generalist) => canvas::GENERALIST,
        };
        match r.role {
            RoleRec::Hunter => {
                c.disc(x, y, marker + 1, canvas::WHITE);
                c.disc(x, y, marker, ink);
            }
            _ => {
                c.rect(
                    x - marker - 1,
                    y - marker - 1,
                    2 * marker + 3,
                    2 * marker + 3,
                    canvas::WHITE,
                );
                c.rect(x - marker, y - marker, 2 * marker + 1, 2 * marker + 1, ink);
            }
        }
    }
}

/// The legend strip from row `y0` down: a swatch and a name for every colour, six a row.
fn legend(c: &mut Canvas, y0: u32) {
    let cell = (c.width / 6) as i64;
    for (i, (ink, name)) in KEY.iter().enumerate() {
        let x = 4 + (i % 6) as i64 * cell;
        let y = y0 as i64 + 3 + (i / 6) as i64 * 16;
        match i {
            // Held tasks with their outline; the waiting line as a line.
            5 => {
                c.rect(x, y, 11, 11, canvas::BLACK);
                c.rect(x + 1, y + 1, 9, 9, *ink);
            }
            11 => c.line((x, y + 5), (x + 10, y + 5), *ink),
            _ => {
                // A grey frame shows white-ish swatches (explored) against the strip.
                c.rect(x, y, 11, 11, canvas::UNKNOWN);
                c.rect(x + 1, y + 1, 9, 9, *ink);
            }
        }
        c.text(x + 15, y - 1, 11.0, name);
    }
}

/// Re-simulate, checking each tick against the recording, and hand each tick that `want`
/// selects to `draw`.
fn drawn_ticks(
    rec: &Recording,
    s: &Style,
    registry: &Registry,
    want: impl Fn(u32) -> bool,
    mut draw: impl FnMut(Canvas) -> Result<(), RecordError>,
) -> Result<u32, RecordError> {
    s.check()?;
    if rec.frames.is_empty() {
        return Err(RecordError::Draw("the recording has no frame".into()));
    }
    let mut dist: Option<Distances> = None;
    let mut drawn = 0;
    let mut failed: Option<RecordError> = None;
    let mut msgs = s.shows_messages(rec).then(|| Messages::new(rec));
    resimulate_in(rec, registry, |w, agents, f| {
        if failed.is_some() {
            return;
        }
        if w.digest() != f.digest {
            failed = Some(RecordError::Draw(format!(
                "the recording differs from its re-simulation at tick {} (see `hgmp replay \
                 --verify`): nothing drawn from there",
                f.tick
            )));
            return;
        }
        if let Some(m) = &mut msgs {
            m.after_tick(f.tick, agents);
        }
        if want(f.tick) {
            let dist = dist.get_or_insert_with(|| Distances::new(w.grid()));
            let paths = planned_paths(w, agents, dist);
            match draw(scene(rec, w, &paths, msgs.as_ref(), f, s)) {
                Ok(()) => drawn += 1,
                Err(e) => failed = Some(e),
            }
        }
    })?;
    match failed {
        Some(e) => Err(e),
        None => Ok(drawn),
    }
}

/// Draw the recording as an animated GIF (ticks 0, K, 2K, ...): returns the number of frames.
/// Built-in allocators only (a user's: [`gif_in`]).
pub fn gif(rec: &Recording, s: &Style, out: impl Write) -> Result<u32, RecordError> {
    gif_in(rec, s, &Registry::built_in(), out)
}

/// As [`gif`], re-simulating with the allocators of `registry`.
pub fn gif_in(
    rec: &Recording,
    s: &Style,
    registry: &Registry,
    out: impl Write,
) -> Result<u32, RecordError> {
    let (w, h) = s.size_of(rec);
    let (w16, h16) = (u16::try_from(w), u16::try_from(h));
    let (Ok(w16), Ok(h16)) = (w16, h16) else {
        return Err(RecordError::Draw(format!(
            "{w}x{h} pixels is larger than a GIF can be (65535): use a smaller --scale"
        )));
    };
    let gif_err = |e: gif::EncodingError| RecordError::Draw(format!("writing the GIF: {e}"));
    let mut enc = gif::Encoder::new(out, w16, h16, &canvas::palette_for(s.shows_messages(rec)))
        .map_err(gif_err)?;
    enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
    let every = s.every;
    drawn_ticks(
        rec,
        s,
        registry,
        |t| t % every == 0,
        |c| {
            let frame = gif::Frame {
                width: w16,
                height: h16,
                delay: s.delay_cs,
                buffer: std::borrow::Cow::Owned(c.pixels),
                ..gif::Frame::default()
            };
            enc.write_frame(&frame).map_err(gif_err)
        },
    )
}

/// Draw one tick as a PNG. Built-in allocators only (a user's: [`png_in`]).
pub fn png(rec: &Recording, tick: u32, s: &Style, out: impl Write) -> Result<(), RecordError> {
    png_in(rec, tick, s, &Registry::built_in(), out)
}

/// As [`png`], re-simulating with the allocators of `registry`.
pub fn png_in(
    rec: &Recording,
    tick: u32,
    s: &Style,
    registry: &Registry,
    out: impl Write,
) -> Result<(), RecordError> {
    if tick as usize >= rec.frames.len() {
        return Err(RecordError::Draw(format!(
            "tick {tick} is not in the recording (ticks 0..={})",
            rec.frames.len().saturating_sub(1)
        )));
    }
    let mut picture = None;
    let cut = Recording {
        frames: rec.frames[..=tick as usize].to_vec(),
        end: None,
        ..rec.clone()
    };
    drawn_ticks(
        &cut,
        s,
        registry,
        |t| t == tick,
        |c| {
            picture = Some(c);
            Ok(())
        },
    )?;
    let c = picture.ok_or_else(|| RecordError::Draw(format!("tick {tick} was not drawn")))?;
    write_png_with(&c, &canvas::palette_for(s.shows_messages(rec)), out)
}

/// An indexed-colour PNG of `c` in the palette of pictures without messages.
pub fn write_png(c: &Canvas, out: impl Write) -> Result<(), RecordError> {
    write_png_with(c, &canvas::palette_bytes(), out)
}

/// An indexed-colour PNG of `c` in `palette` (`r g b` bytes; every ink of `c` must be in it).
pub fn write_png_with(c: &Canvas, palette: &[u8], out: impl Write) -> Result<(), RecordError> {
    let png_err = |e: png::EncodingError| RecordError::Draw(format!("writing the PNG: {e}"));
    let mut enc = png::Encoder::new(out, c.width, c.height);
    enc.set_color(png::ColorType::Indexed);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_palette(palette.to_vec());
    let mut w = enc.write_header().map_err(png_err)?;
    w.write_image_data(&c.pixels).map_err(png_err)?;
    w.finish().map_err(png_err)
}
