//! What a controlled agent observes, and the byte layout that carries it to Python: after each
//! tick one frame holds, for every controlled agent in order, its reward, tile, holding and plan
//! state, whether it is alive, a square window of the team's known map around it, and a board
//! summary for all. `hgmp/env.py` reads the frame with a NumPy structured dtype of the same
//! fields in the same order (packed, little-endian).

use hgmp_engine::stepping::{Stepper, holding, plan};
use hgmp_model::grid::{Connectivity, Tile};
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;

/// Window cells: a tile no one knows (or has forgotten), ...
pub const UNKNOWN: i8 = 0;
/// ... a known free tile, ...
pub const FREE: i8 = 1;
/// ... a blocked tile or off the grid (agents know the walls), ...
pub const BLOCKED: i8 = 2;
/// ... a tile with a task the team knows of (on the board, held, or in a plan).
pub const TASK: i8 = 3;

/// The moves an action names, after DEFAULT and STAY: north, east, south, west, then (on a grid
/// of 8-neighbour moves) north-east, south-east, south-west, north-west. y grows southward.
pub const DIRECTIONS: [(i32, i32); 8] = [
    (0, -1),
    (1, 0),
    (0, 1),
    (-1, 0),
    (1, -1),
    (1, 1),
    (-1, 1),
    (-1, -1),
];

/// The shape of a frame: which agents, how large a window, the bounds of the spaces.
#[derive(Debug)]
pub struct Layout {
    /// The controlled agents' slots, in sender order.
    pub slots: Vec<usize>,
    ids: Vec<AgentId>,
    /// The cost weight of each controlled agent's distance (rho of its role, SPEC section 9).
    rho: Vec<f64>,
    /// The window's side (odd).
    pub window: u32,
    width: u32,
    height: u32,
    eight: bool,
    /// The largest plan (a gatherer's queue; a generalist's one claim).
    pub plan_max: u32,
    /// The largest board (one announcement per hunter).
    pub board_max: u32,
}

impl Layout {
    pub fn new(params: &Params, slots: Vec<usize>, window: u32) -> Self {
        let agents = params.agents();
        let ids: Vec<AgentId> = slots.iter().map(|&k| agents[k]).collect();
        let rho = ids
            .iter()
            .map(|id| match id.role {
                Role::Hunter => params.rho_hunter,
                Role::Gatherer | Role::Generalist => params.rho_gatherer,
            })
            .collect();
        Layout {
            slots,
            ids,
            rho,
            window,
            width: params.grid_width,
            height: params.grid_height,
            eight: params.connectivity == Connectivity::Eight,
            plan_max: params.gatherer_queue.max(1),
            board_max: params.hunters,
        }
    }

    /// The number of moves (4 or 8).
    pub fn moves(&self) -> usize {
        if self.eight { 8 } else { 4 }
    }

    /// The bytes of a frame: per agent reward (f64), tile (2 x i32), state (2 x i32), then the
    /// board (3 x i32), alive (u8 per agent), done (u8), the windows (i8, agent x row x column).
    pub fn frame_bytes(&self) -> usize {
        let n = self.slots.len();
        let k = self.window as usize;
        n * 8 + n * 8 + n * 8 + 12 + n + 1 + n * k * k
    }

    /// The tile that direction `dir` leads to from the agent's, if it is on the grid.
    pub fn target(&self, stepper: &Stepper, slot: usize, dir: u8) -> Option<Tile> {
        let &(dx, dy) = DIRECTIONS[..self.moves()].get(usize::from(dir))?;
        let id = stepper.steps().get(slot)?.0;
        let (x, y) = stepper.world().grid().xy(stepper.world().position(id)?);
        let (nx, ny) = (x as i64 + i64::from(dx), y as i64 + i64::from(dy));
        let inside =
            (0..i64::from(self.width)).contains(&nx) && (0..i64::from(self.height)).contains(&ny);
        inside.then(|| stepper.world().grid().tile(nx as u32, ny as u32))
    }
}

/// The frame's bytes and what a reward needs from the last tick.
#[derive(Debug)]
pub struct Frame {
    buf: Vec<u8>,
    /// Each controlled agent's incentive and distance after the last tick.
    books: Vec<(f64, f64)>,
    /// Tiles of the tasks the team knows of (scratch).
    tasks: Vec<Tile>,
    windows: Vec<i8>,
}

impl Frame {
    pub fn new(layout: &Layout) -> Self {
        Frame {
            buf: Vec::with_capacity(layout.frame_bytes()),
            books: vec![(0.0, 0.0); layout.slots.len()],
            tasks: Vec::new(),
            windows: Vec::new(),
        }
    }

    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// A new mission: its rewards count from its books at the start.
    pub fn reset(&mut self, layout: &Layout, stepper: &Stepper) {
        for (b, id) in self.books.iter_mut().zip(&layout.ids) {
            *b = stepper
                .world()
                .book(*id)
                .map_or((0.0, 0.0), |k| (k.incentive, k.distance));
        }
    }

    /// The frame of the mission as it is now (at the moves of its current tick, or finished).
    /// An agent in `lost` (lost in the tick just ended) is not alive in it, even if its restart
    /// rule has brought a fresh one back since: that agent's episode ended.
    pub fn write(&mut self, layout: &Layout, stepper: &Stepper, lost: &[AgentId]) {
        let world = stepper.world();
        self.buf.clear();
        for ((b, id), rho) in self.books.iter_mut().zip(&layout.ids).zip(&layout.rho) {
            let now = world.book(*id).map_or(*b, |k| (k.incentive, k.distance));
            let reward = (now.0 - b.0) - rho * (now.1 - b.1);
            *b = now;
            self.buf.extend_from_slice(&reward.to_le_bytes());
        }
        for id in &layout.ids {
            let (x, y) = world.position(*id).map_or((0, 0), |t| world.grid().xy(t));
            self.put_i32(&[x as i32, y as i32]);
        }
        for &slot in &layout.slots {
            let agent = &stepper.agents()[slot];
            let held = i32::from(holding(agent).is_some());
            self.put_i32(&[held, plan(agent).count() as i32]);
        }
        let tick = world.tick();
        let oldest = world.board().iter().map(|a| a.first_posted).min();
        let wait = oldest.map_or(0, |t| tick.saturating_sub(t));
        self.put_i32(&[tick as i32, world.board().len() as i32, wait as i32]);
        for id in &layout.ids {
            let alive = world.alive(*id).unwrap_or(false) && !lost.contains(id);
            self.buf.push(u8::from(alive));
        }
        self.buf.push(u8::from(stepper.finished()));
        self.write_windows(layout, stepper);
        debug_assert_eq!(self.buf.len(), layout.frame_bytes());
    }

    fn put_i32(&mut self, values: &[i32]) {
        for v in values {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// Every controlled agent's window, row by row from the north-west corner, centred on it.
    fn write_windows(&mut self, layout: &Layout, stepper: &Stepper) {
        let world = stepper.world();
        let grid = world.grid();
        let known = world.known();
        let tick = world.tick();
        self.tasks.clear();
        self.tasks.extend(world.board().iter().map(|a| a.tile));
        for agent in stepper.agents() {
            if let Some(task) = holding(agent) {
                self.tasks
                    .extend(world.tasks().get(task as usize).map(|t| t.tile));
            }
            self.tasks.extend(plan(agent).map(|(_, tile)| tile));
        }
        let k = layout.window as i64;
        let r = k / 2;
        let (w, h) = (i64::from(layout.width), i64::from(layout.height));
        self.windows.clear();
        self.windows
            .resize(layout.ids.len() * (k * k) as usize, BLOCKED);
        for (a, id) in layout.ids.iter().enumerate() {
            let Some(at) = world.position(*id) else {
                continue;
            };
            let (cx, cy) = grid.xy(at);
            let (x0, y0) = (i64::from(cx) - r, i64::from(cy) - r);
            let cells = &mut self.windows[a * (k * k) as usize..(a + 1) * (k * k) as usize];
            for row in 0..k {
                let y = y0 + row;
                if !(0..h).contains(&y) {
                    continue;
                }
                for col in 0..k {
                    let x = x0 + col;
                    if !(0..w).contains(&x) {
                        continue;
                    }
                    let t = grid.tile(x as u32, y as u32);
                    cells[(row * k + col) as usize] = if !grid.is_free(t) {
                        BLOCKED
                    } else if known.is_known(t, tick) {
                        FREE
                    } else {
                        UNKNOWN
                    };
                }
            }
            for &t in &self.tasks {
                let (tx, ty) = grid.xy(t);
                let (col, row) = (i64::from(tx) - x0, i64::from(ty) - y0);
                if (0..k).contains(&col) && (0..k).contains(&row) {
                    cells[(row * k + col) as usize] = TASK;
                }
            }
        }
        self.buf
            .extend(self.windows.iter().map(|&c| c.to_le_bytes()[0]));
    }
}
