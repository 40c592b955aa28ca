//! Negotiation messages on an imperfect network (SPEC section 12), drawn over the recorded
//! frames. The recording does not hold them (its format is that of any mission): they come from
//! the same re-simulation as the explored map, which gives after every tick the messages each
//! agent sent in it, with their fates (`hgmp_model::link::Link::sent`).
//!
//! Which frames show a message sent in tick `t` (a frame is the world at the end of its tick):
//! - delivered in tick `at` (phase 4): it is on its way in the frames of ticks `t..=at-1`, as a
//!   line from the sender's tile to the receiver's tile where they stand in that frame. With
//!   `at == t` (no latency towards that role) it is never on its way, and nothing is drawn.
//! - lost, or out of range: marked in the frame of tick `t` only, by a short line from the sender
//!   towards the receiver ending in a cross (lost) or a bar across it (out of range).
//!
//! In a GIF of every K-th tick a message shows only in the drawn frames among those (`--every 1`
//! shows every one). Messages to hunters are violet and dashed, messages to gatherers crimson and
//! solid; the marks are black. A recording whose mission missed a deadline cannot be re-simulated for sure past it: no
//! message is drawn from that tick on ([`Messages::stop`]).

use super::canvas::{self, Canvas, Ink};
use crate::format::{AgentRef, Frame, RoleRec};
use crate::reader::Recording;
use hgmp_engine::inproc::InProc;
use hgmp_model::comms::Fate;
use hgmp_model::link::Sent;
use hgmp_model::messages::{AgentId, Role};

/// The dash of a line to a hunter: pixels on, pixels off.
const DASH: (u32, u32) = (4, 3);

/// The messages to draw in the frame of the current tick, updated after every tick.
#[derive(Clone, Debug, Default)]
pub struct Messages {
    /// Sent in this tick or before and delivered after it, or lost in this tick.
    live: Vec<Sent>,
    tick: u32,
    /// The first tick from which the re-simulation cannot follow the mission for sure.
    stop: Option<u32>,
}

/// What a frame shows, counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Shown {
    pub to_gatherers: usize,
    pub to_hunters: usize,
    pub lost: usize,
    pub out_of_range: usize,
}

impl Messages {
    pub fn new(rec: &Recording) -> Self {
        Messages {
            live: Vec::new(),
            tick: 0,
            stop: crate::replay::untrusted_from(rec),
        }
    }

    /// The tick from which no message is drawn: the re-simulation cannot follow the mission
    /// for sure from there (`replay::untrusted_from`: a missed deadline, or a loss in a
    /// recording of format 2 or 3).
    pub fn stop(&self) -> Option<u32> {
        self.stop
    }

    /// After tick `tick` of the re-simulation: forget what was delivered or marked before, and
    /// take what every agent sent in this tick.
    pub fn after_tick(&mut self, tick: u32, agents: &InProc) {
        self.tick = tick;
        self.live
            .retain(|s| matches!(s.fate, Fate::Deliver { at } if at > tick));
        if self.stop.is_some_and(|s| tick >= s) {
            self.live.clear();
            return;
        }
        for a in agents.agents() {
            if let Some(link) = a.link() {
                // Only this tick's: a link that did not begin this tick still has older ones.
                let new = link.sent().iter().filter(|s| s.tick == tick);
                self.live.extend(new.filter(|s| shown(s, tick)));
            }
        }
    }

    /// The messages of this tick's frame.
    pub fn current(&self) -> impl Iterator<Item = &Sent> {
        self.live.iter().filter(|s| shown(s, self.tick))
    }

    pub fn count(&self) -> Shown {
        let mut n = Shown::default();
        for s in self.current() {
            match (s.fate, s.to.role) {
                (Fate::Lost, _) => n.lost += 1,
                (Fate::OutOfRange, _) => n.out_of_range += 1,
                (Fate::Deliver { .. }, Role::Hunter) => n.to_hunters += 1,
                (Fate::Deliver { .. }, _) => n.to_gatherers += 1,
            }
        }
        n
    }

    /// The lines (messages on their way, and the stubs of lost ones): under the agents' markers.
    pub fn draw_lines(&self, c: &mut Canvas, rec: &Recording, f: &Frame, geo: &Geometry) {
        for s in self.current() {
            let Some((a, b)) = ends(rec, f, s, geo) else {
                continue;
            };
            let (ink, dash) = style_of(s);
            match s.fate {
                Fate::Deliver { .. } => c.thick_line(a, b, ink, dash),
                Fate::Lost | Fate::OutOfRange => c.thick_line(a, stub(a, b, geo).0, ink, dash),
            }
        }
    }

    /// The marks of lost and out-of-range messages: over the agents' markers.
    pub fn draw_marks(&self, c: &mut Canvas, rec: &Recording, f: &Frame, geo: &Geometry) {
        for s in self.current() {
            let Some((a, b)) = ends(rec, f, s, geo) else {
                continue;
            };
            let (end, (ux, uy)) = stub(a, b, geo);
            let m = geo.mark * std::f64::consts::FRAC_1_SQRT_2;
            let at = |t: f64, (px, py): (f64, f64)| {
                (
                    end.0 + (px * t).round() as i64,
                    end.1 + (py * t).round() as i64,
                )
            };
            let strokes = match s.fate {
                Fate::Deliver { .. } => continue,
                // A cross: the two diagonals of the direction.
                Fate::Lost => [
                    (at(-m, (ux - uy, uy + ux)), at(m, (ux - uy, uy + ux))),
                    (at(-m, (ux + uy, uy - ux)), at(m, (ux + uy, uy - ux))),
                ],
                // A bar across the direction (drawn twice: one stroke).
                Fate::OutOfRange => {
                    let m = geo.mark;
                    let bar = (at(-m, (-uy, ux)), at(m, (-uy, ux)));
                    [bar, bar]
                }
            };
            // Black on a white halo: the mark tells the fate, the stub's colour the direction.
            for (p, q) in strokes {
                for (dx, dy) in [(-1, -1), (1, -1), (-1, 1), (1, 1)] {
                    c.thick_line(
                        (p.0 + dx, p.1 + dy),
                        (q.0 + dx, q.1 + dy),
                        canvas::WHITE,
                        None,
                    );
                }
            }
            for (p, q) in strokes {
                c.thick_line(p, q, canvas::BLACK, None);
            }
        }
    }
}

/// Where tiles are drawn, and how big the marks are.
pub struct Geometry {
    pub left: i64,
    pub top: i64,
    pub width: u32,
    /// Pixels per tile.
    pub scale: i64,
    /// Half the size of a cross or bar, in pixels.
    pub mark: f64,
}

impl Geometry {
    pub fn new(left: i64, top: i64, width: u32, scale: u32) -> Self {
        Geometry {
            left,
            top,
            width: width.max(1),
            scale: scale as i64,
            mark: (scale as f64 / 2.0 + 1.0).max(2.0),
        }
    }

    fn centre(&self, t: u32) -> (i64, i64) {
        let (x, y) = ((t % self.width) as i64, (t / self.width) as i64);
        (
            self.left + x * self.scale + self.scale / 2,
            self.top + y * self.scale + self.scale / 2,
        )
    }
}

/// Whether the frame of `tick` shows `s` (sent in `tick` or before).
fn shown(s: &Sent, tick: u32) -> bool {
    match s.fate {
        Fate::Deliver { at } => s.tick <= tick && tick < at,
        Fate::Lost | Fate::OutOfRange => s.tick == tick,
    }
}

fn style_of(s: &Sent) -> (Ink, Option<(u32, u32)>) {
    match s.to.role {
        Role::Hunter => (canvas::TO_HUNTER, Some(DASH)),
        _ => (canvas::TO_GATHERER, None),
    }
}

/// The tile centres of the sender and the receiver in frame `f` (none: an agent the recording
/// does not have).
fn ends(rec: &Recording, f: &Frame, s: &Sent, geo: &Geometry) -> Option<((i64, i64), (i64, i64))> {
    let tile = |id: AgentId| {
        let role = match id.role {
            Role::Hunter => RoleRec::Hunter,
            Role::Gatherer => RoleRec::Gatherer,
            Role::Generalist => RoleRec::Generalist,
        };
        let want = AgentRef {
            role,
            index: id.index,
        };
        let i = rec.header.agents.iter().position(|r| *r == want)?;
        f.agents.get(i).map(|a| geo.centre(a.tile))
    };
    Some((tile(s.from)?, tile(s.to)?))
}

/// The end of a lost message's stub, from `a` towards `b` (three tiles, at most the whole way),
/// and the unit direction (to the right when both stand on one tile).
fn stub(a: (i64, i64), b: (i64, i64), geo: &Geometry) -> ((i64, i64), (f64, f64)) {
    let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
    let d = (dx * dx + dy * dy).sqrt();
    let (ux, uy) = if d < 1.0 {
        (1.0, 0.0)
    } else {
        (dx / d, dy / d)
    };
    let len = (3.0 * geo.scale as f64).max(12.0);
    let len = if d < 1.0 { len } else { len.min(d) };
    let end = (
        a.0 + (ux * len).round() as i64,
        a.1 + (uy * len).round() as i64,
    );
    (end, (ux, uy))
}

/// The legend's row of messages from `(x0, y)`: a swatch and a name for each, with this
/// frame's count.
pub fn legend_row(c: &mut Canvas, y: i64, n: Shown) {
    c.text(4, y - 1, 11.0, "messages");
    let x0 = 64;
    let cell = (c.width as i64 - x0) / 4;
    let items = [
        (format!("to gatherers {}", n.to_gatherers), 0),
        (format!("to hunters {}", n.to_hunters), 1),
        (format!("lost {}", n.lost), 2),
        (format!("out of range {}", n.out_of_range), 3),
    ];
    for (name, i) in items {
        let x = x0 + i * cell;
        let mid = y + 5;
        match i {
            0 => c.thick_line((x, mid), (x + 10, mid), canvas::TO_GATHERER, None),
            1 => c.thick_line((x, mid), (x + 10, mid), canvas::TO_HUNTER, Some((3, 2))),
            2 => {
                c.thick_line((x + 1, mid - 4), (x + 8, mid + 3), canvas::BLACK, None);
                c.thick_line((x + 1, mid + 3), (x + 8, mid - 4), canvas::BLACK, None);
            }
            _ => {
                c.thick_line((x, mid), (x + 6, mid), canvas::BLACK, None);
                c.thick_line((x + 6, mid - 4), (x + 6, mid + 4), canvas::BLACK, None);
            }
        }
        c.text(x + 15, y - 1, 11.0, &name);
    }
}
