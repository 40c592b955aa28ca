//! A small indexed-colour raster: rectangles, lines, discs and text, each pixel an index into
//! [`PALETTE`], so that a GIF frame needs no colour quantisation and the same frame always gives
//! the same bytes. Text is DejaVu Sans (the font of the lab's figures, compiled in): no system
//! font is needed.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

static FONT_BYTES: &[u8] = include_bytes!("../../../hgmp-lab/fonts/DejaVuSans.ttf");

/// A palette index.
pub type Ink = u8;

/// The colours, by index: Okabe-Ito's colour-blind-safe set for everything that moves or
/// matters, greys for the map, and a grey ramp for anti-aliased text.
pub const PALETTE: [[u8; 3]; 24] = [
    [255, 255, 255], // 0 white: caption background
    [0, 0, 0],       // 1 black: obstacles, text
    [96, 96, 96],    // 2 dark grey: unknown tiles
    [236, 236, 236], // 3 light grey: explored tiles
    [86, 180, 233],  // 4 Okabe-Ito sky blue: frontier tiles
    [213, 94, 0],    // 5 vermillion: hidden tasks
    [230, 159, 0],   // 6 orange: held tasks, a waiting hunter's line
    [204, 121, 167], // 7 reddish purple: assigned tasks
    [0, 114, 178],   // 8 blue: hunters
    [0, 158, 115],   // 9 bluish green: gatherers and their paths
    [240, 228, 66],  // 10 yellow: generalists
    [160, 160, 160], // 11 mid grey: lost agents
    // 12..=23: the text ramp, from white (12) to black (23).
    [255, 255, 255],
    [232, 232, 232],
    [209, 209, 209],
    [185, 185, 185],
    [162, 162, 162],
    [139, 139, 139],
    [116, 116, 116],
    [93, 93, 93],
    [70, 70, 70],
    [46, 46, 46],
    [23, 23, 23],
    [0, 0, 0],
];

pub const WHITE: Ink = 0;
pub const BLACK: Ink = 1;
pub const UNKNOWN: Ink = 2;
pub const EXPLORED: Ink = 3;
pub const FRONTIER: Ink = 4;
pub const HIDDEN: Ink = 5;
pub const HELD: Ink = 6;
pub const ASSIGNED: Ink = 7;
pub const HUNTER: Ink = 8;
pub const GATHERER: Ink = 9;
pub const GENERALIST: Ink = 10;
pub const LOST: Ink = 11;
const RAMP: Ink = 12;
const RAMP_LEN: usize = 12;

/// The inks that only pictures of an imperfect network use (SPEC section 12), after
/// [`PALETTE`]: a picture of a perfect network keeps the palette, hence the bytes, it had.
pub const MESSAGE_PALETTE: [[u8; 3]; 2] = [
    [170, 0, 60],   // 24 crimson: messages from a hunter to a gatherer
    [100, 40, 170], // 25 violet: messages from a gatherer to a hunter (dashed)
];

pub const TO_GATHERER: Ink = 24;
pub const TO_HUNTER: Ink = 25;

/// The palette as `r g b r g b ...` bytes (what GIF and PNG want).
pub fn palette_bytes() -> Vec<u8> {
    PALETTE.iter().flatten().copied().collect()
}

/// The palette of a picture with messages drawn ([`MESSAGE_PALETTE`] appended) or without
/// (exactly [`palette_bytes`]).
pub fn palette_for(messages: bool) -> Vec<u8> {
    let mut p = palette_bytes();
    if messages {
        p.extend(MESSAGE_PALETTE.iter().flatten());
    }
    p
}

/// An image of palette indices.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Ink>,
}

impl Canvas {
    pub fn new(width: u32, height: u32, ink: Ink) -> Self {
        Canvas {
            width,
            height,
            pixels: vec![ink; width as usize * height as usize],
        }
    }

    fn put(&mut self, x: i64, y: i64, ink: Ink) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            self.pixels[y as usize * self.width as usize + x as usize] = ink;
        }
    }

    /// The pixel at (x, y), if inside.
    pub fn at(&self, x: u32, y: u32) -> Option<Ink> {
        (x < self.width && y < self.height)
            .then(|| self.pixels[y as usize * self.width as usize + x as usize])
    }

    pub fn rect(&mut self, x: i64, y: i64, w: i64, h: i64, ink: Ink) {
        for yy in y.max(0)..(y + h).min(self.height as i64) {
            for xx in x.max(0)..(x + w).min(self.width as i64) {
                self.pixels[yy as usize * self.width as usize + xx as usize] = ink;
            }
        }
    }

    /// A line of width 1.
    pub fn line(&mut self, a: (i64, i64), b: (i64, i64), ink: Ink) {
        bresenham(a, b, |x, y| self.put(x, y, ink));
    }

    /// A line two pixels wide; `dash` (pixels on, pixels off) makes it dashed.
    pub fn thick_line(&mut self, a: (i64, i64), b: (i64, i64), ink: Ink, dash: Option<(u32, u32)>) {
        // The second pixel goes across the line's main direction.
        let (ox, oy) = if (b.0 - a.0).abs() >= (b.1 - a.1).abs() {
            (0, 1)
        } else {
            (1, 0)
        };
        let mut n: u32 = 0;
        bresenham(a, b, |x, y| {
            if dash.is_none_or(|(on, off)| n % (on + off).max(1) < on) {
                self.put(x, y, ink);
                self.put(x + ox, y + oy, ink);
            }
            n = n.wrapping_add(1);
        });
    }

    /// A filled disc of radius `r` pixels centred on (cx, cy).
    pub fn disc(&mut self, cx: i64, cy: i64, r: i64, ink: Ink) {
        for y in -r..=r {
            for x in -r..=r {
                if x * x + y * y <= r * r + r / 2 {
                    self.put(cx + x, cy + y, ink);
                }
            }
        }
    }

    /// Text in black on a white background, its top left at (x, y), `size` pixels high.
    pub fn text(&mut self, x: i64, y: i64, size: f32, text: &str) {
        let font = FontRef::try_from_slice(FONT_BYTES).expect("the embedded font parses");
        let scaled = font.as_scaled(PxScale::from(size));
        let mut caret = x as f32;
        let baseline = y as f32 + scaled.ascent();
        let mut last = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(prev) = last {
                caret += scaled.kern(prev, id);
            }
            let glyph = id.with_scale_and_position(PxScale::from(size), point(caret, baseline));
            caret += scaled.h_advance(id);
            last = Some(id);
            if let Some(outline) = font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, cov| {
                    let level = (cov.clamp(0.0, 1.0) * (RAMP_LEN - 1) as f32).round() as usize;
                    if level > 0 {
                        self.put(
                            b.min.x as i64 + gx as i64,
                            b.min.y as i64 + gy as i64,
                            RAMP + level as Ink,
                        );
                    }
                });
            }
        }
    }
}

/// Every pixel of the line from `a` to `b`, both ends included (Bresenham), in order.
fn bresenham((x0, y0): (i64, i64), (x1, y1): (i64, i64), mut pixel: impl FnMut(i64, i64)) {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    loop {
        pixel(x, y);
        if x == x1 && y == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}
