//! Drawing the viewer's screen (ratatui): the status line, the grid, the agents, the board and
//! the recent agreements and faults.

use super::state::{RECENT, WatchState};
use hgmp_model::messages::Role;
use hgmp_record::format::{AgentFrame, Frame, TaskStateRec};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Cell, Paragraph, Row, Table};
use std::collections::VecDeque;

// Okabe-Ito, as in the GIF (README: colours).
const BLUE: Color = Color::Rgb(0, 114, 178);
const GREEN: Color = Color::Rgb(0, 158, 115);
const YELLOW: Color = Color::Rgb(240, 228, 66);
const VERMILLION: Color = Color::Rgb(213, 94, 0);
const ORANGE: Color = Color::Rgb(230, 159, 0);
const PURPLE: Color = Color::Rgb(204, 121, 167);
const GREY: Color = Color::Rgb(120, 120, 120);

impl WatchState {
    /// Draw the whole screen.
    pub fn render(&self, f: &mut ratatui::Frame) {
        let [status, body] =
            Layout::vertical([Constraint::Length(3), Constraint::Min(5)]).areas(f.area());
        f.render_widget(self.status(), status);
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(body);
        f.render_widget(self.grid_view(left), left);
        let n = self.agents.len() as u16;
        let [table, board, agreements, faults] = Layout::vertical([
            Constraint::Length(n + 3),
            Constraint::Length((self.params.hunters.min(6) as u16) + 2),
            Constraint::Length(RECENT as u16 / 2 + 2),
            Constraint::Min(3),
        ])
        .areas(right);
        f.render_widget(self.agent_table(table.width), table);
        f.render_widget(self.board(), board);
        f.render_widget(
            list("recent agreements (since attached)", &self.agreements),
            agreements,
        );
        f.render_widget(list("faults (since attached)", &self.faults), faults);
    }

    fn status(&self) -> Paragraph<'_> {
        let (tick, gathered, eta) = match &self.frame {
            Some(f) => (
                format!("{} of {}", f.tick, self.params.iterations),
                f.gathered_total.to_string(),
                format!("{:.4}", f.eta_t),
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        let latency = match self.latency_last {
            Some(l) => format!(
                "{:.2} ms (mean {:.2} ms)",
                l.as_secs_f64() * 1e3,
                self.latency_sum.as_secs_f64() * 1e3 / self.frames_received.max(1) as f64
            ),
            None => "-".into(),
        };
        let state = match (self.finished, self.frame.is_none(), self.interactive) {
            (true, _, true) => "mission finished; q quits",
            (true, _, false) => "mission finished",
            (false, true, true) => {
                "waiting for the first frame; q quits the viewer, not the mission"
            }
            (false, true, false) => "waiting for the first frame",
            (false, false, true) => "live; q quits the viewer, not the mission",
            (false, false, false) => "live",
        };
        Paragraph::new(vec![
            Line::from(vec![
                Span::styled(
                    format!("mission {}  ", self.mission),
                    Style::default().add_modifier(Modifier::BOLD),
                ),
                Span::raw(format!(
                    "tick {tick}  gathered {gathered}  eta_t {eta}  {:.0} ticks/s  frame age {latency}",
                    self.tick_rate()
                )),
            ]),
            Line::from(state),
        ])
        .block(Block::default().borders(Borders::BOTTOM))
    }

    /// The grid, scaled so that it fits: each cell shows a block of tiles, two characters wide.
    fn grid_view(&self, area: Rect) -> Paragraph<'_> {
        let (w, h) = (self.grid.width(), self.grid.height());
        let cols = (area.width.saturating_sub(2) / 2).max(1) as u32;
        let rows = area.height.saturating_sub(2).max(1) as u32;
        let b = w.div_ceil(cols).max(h.div_ceil(rows)).max(1);
        let (bw, bh) = (w.div_ceil(b), h.div_ceil(b));
        // What each block shows, the most important thing winning.
        let mut cells: Vec<(u8, Span<'static>)> = vec![(0, Span::raw("  ")); (bw * bh) as usize];
        let mut put = |tile: u32, rank: u8, span: Span<'static>| {
            let (x, y) = self.grid.xy(tile);
            let i = ((y / b) * bw + x / b) as usize;
            if let Some(c) = cells.get_mut(i)
                && rank > c.0
            {
                *c = (rank, span);
            }
        };
        for t in 0..self.grid.len() as u32 {
            if !self.grid.is_free(t) {
                put(t, 1, Span::styled("██", Style::default().fg(GREY)));
            }
        }
        if let Some(f) = &self.frame {
            for t in &f.tasks {
                let (rank, s, c) = match t.state {
                    TaskStateRec::Hidden => (2, "• ", VERMILLION),
                    TaskStateRec::Held(_) => (3, "◆ ", ORANGE),
                    TaskStateRec::Assigned(_) => (3, "+ ", PURPLE),
                };
                put(t.tile, rank, Span::styled(s, Style::default().fg(c)));
            }
            for (a, id) in f.agents.iter().zip(&self.agents) {
                let (letter, colour) = match (a.alive, id.role) {
                    (false, _) => ('x', GREY),
                    (_, Role::Hunter) => ('H', BLUE),
                    (_, Role::Gatherer) => ('G', GREEN),
                    (_, Role::Generalist) => ('S', YELLOW),
                };
                put(
                    a.tile,
                    4,
                    Span::styled(
                        format!("{letter}{}", id.index % 10),
                        Style::default().fg(colour).add_modifier(Modifier::BOLD),
                    ),
                );
            }
        }
        let lines: Vec<Line> = (0..bh)
            .map(|y| {
                Line::from(
                    (0..bw)
                        .map(|x| cells[(y * bw + x) as usize].1.clone())
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(format!(
            " {w}x{h} grid, {b}x{b} tiles per cell: H hunter, G gatherer, S generalist, • hidden, ◆ held, + assigned "
        )))
    }

    /// The agents' table for a box `width` columns wide: the columns that fit, whole, in the
    /// order role, id, state, tasks, alive, eta, distance (never a header cut to `rol`).
    fn agent_table(&self, width: u16) -> Table<'_> {
        let role_width = self
            .agents
            .iter()
            .map(|a| a.role.name().len() as u16)
            .max()
            .unwrap_or(4)
            .max(4);
        // (header, width, how the state column may shrink), in the order they are given up.
        const STATE_MIN: u16 = 12;
        let all: [(&str, u16); 7] = [
            ("role", role_width),
            ("id", 3),
            ("state", STATE_MIN),
            ("tasks", 5),
            ("alive", 5),
            ("eta", 7),
            ("distance", 8),
        ];
        let inner = width.saturating_sub(2);
        let mut shown = 0;
        let mut used = 0u16;
        for (i, (_, w)) in all.iter().enumerate() {
            let need = used + w + u16::from(i > 0);
            if need > inner && i >= 3 {
                break;
            }
            used = need;
            shown = i + 1;
        }
        // Columns in display order, kept if shown.
        let order = ["role", "id", "state", "tasks", "distance", "eta", "alive"];
        let keep: Vec<&str> = order
            .into_iter()
            .filter(|h| all[..shown].iter().any(|(k, _)| k == h))
            .collect();
        let widths: Vec<Constraint> = keep
            .iter()
            .map(|h| match *h {
                "state" => Constraint::Min(STATE_MIN),
                h => Constraint::Length(all.iter().find(|(k, _)| *k == h).map_or(3, |c| c.1)),
            })
            .collect();
        let header = Row::new(keep.clone()).style(Style::default().add_modifier(Modifier::BOLD));
        let rows: Vec<Row> = match &self.frame {
            None => Vec::new(),
            Some(f) => f
                .agents
                .iter()
                .zip(&self.agents)
                .enumerate()
                .map(|(slot, (a, id))| {
                    let state = agent_state(f, slot, a, id.role);
                    let eta = hgmp_model::metrics::effectiveness(a.tasks, a.cost);
                    let colour = match (a.alive, id.role) {
                        (false, _) => GREY,
                        (_, Role::Hunter) => BLUE,
                        (_, Role::Gatherer) => GREEN,
                        (_, Role::Generalist) => YELLOW,
                    };
                    let cells: Vec<Cell> = keep
                        .iter()
                        .map(|h| match *h {
                            "role" => Cell::from(id.role.name()).style(Style::default().fg(colour)),
                            "id" => Cell::from(id.index.to_string()),
                            "state" => Cell::from(state.clone()),
                            "tasks" => Cell::from(a.tasks.to_string()),
                            "distance" => Cell::from(format!("{:.0}", a.distance)),
                            "eta" => Cell::from(format!("{eta:.4}")),
                            _ => Cell::from(if a.alive { "yes" } else { "no" }),
                        })
                        .collect();
                    Row::new(cells)
                })
                .collect(),
        };
        Table::new(rows, widths)
            .header(header)
            .block(Block::default().borders(Borders::ALL).title(" agents "))
    }

    fn board(&self) -> Paragraph<'_> {
        let lines: Vec<Line> = match &self.frame {
            Some(f) if !f.board.is_empty() => f
                .board
                .iter()
                .map(|b| {
                    let (x, y) = self.grid.xy(b.tile);
                    Line::from(format!(
                        "hunter:{} task {} at ({x},{y}) cost {:.1} posted t{}",
                        b.hunter, b.task, b.cost, b.first_posted
                    ))
                })
                .collect(),
            _ => vec![Line::from("(empty)")],
        };
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(" board "))
    }
}

fn list<'a>(title: &'a str, items: &'a VecDeque<String>) -> Paragraph<'a> {
    let lines: Vec<Line> = if items.is_empty() {
        vec![Line::from("(none)")]
    } else {
        items.iter().map(|s| Line::from(s.as_str())).collect()
    };
    Paragraph::new(lines).block(
        Block::default()
            .borders(Borders::ALL)
            .title(format!(" {title} ")),
    )
}

/// The screen as text, one line per terminal row (trailing blanks trimmed).
pub fn screen_text(state: &WatchState, cols: u16, rows: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(cols, rows)).expect("a test terminal");
    t.draw(|f| state.render(f)).expect("drawing to a buffer");
    let buf = t.backend().buffer();
    let mut out = String::new();
    for y in 0..rows {
        let mut line = String::new();
        for x in 0..cols {
            line.push_str(buf[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// What an agent is doing, in words: lost, exploring, holding a task (and how long it has
/// waited on the board), gathering with a plan of n tasks, or idle.
fn agent_state(f: &Frame, slot: usize, a: &AgentFrame, role: Role) -> String {
    let queue = f
        .tasks
        .iter()
        .filter(|t| t.state == TaskStateRec::Assigned(slot as u32))
        .count();
    match (a.alive, role, a.holding) {
        (false, _, _) => "lost".to_string(),
        (_, Role::Hunter, Some(t)) => {
            let since = f
                .board
                .iter()
                .find(|b| b.task == t)
                .map_or(String::new(), |b| {
                    format!(", waiting {}", f.tick.saturating_sub(b.first_posted))
                });
            format!("holds task {t}{since}")
        }
        (_, Role::Hunter, None) => "exploring".into(),
        (_, Role::Gatherer, _) if queue > 0 => format!("gathering, plan {queue}"),
        (_, Role::Gatherer, _) => "idle".into(),
        (_, Role::Generalist, Some(t)) => format!("to task {t}"),
        (_, Role::Generalist, None) => "exploring".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    fn state() -> WatchState {
        let p = hgmp_config::parse(
            "",
            std::path::Path::new("."),
            &["grid.width=30".into(), "grid.height=20".into()],
        )
        .expect("a config");
        WatchState::new("demo", p).ok().expect("a state")
    }

    #[test]
    fn the_first_screen_before_any_frame() {
        let s = screen_text(&state(), 120, 36);
        assert!(s.contains("mission demo"), "{s}");
        assert!(s.contains("waiting for the first frame"), "{s}");
        assert!(s.contains("30x20 grid"), "{s}");
        assert!(s.contains(" agents "), "{s}");
        assert!(s.contains(" board "), "{s}");
        assert!(s.contains("(empty)"), "{s}");
    }

    /// The agents' columns fit the terminal: whole headers at 100 columns (not `rol`, `ali`),
    /// every column at 160; a headless screen does not offer keys.
    #[test]
    fn the_agents_columns_fit_the_width_and_headless_has_no_keys() {
        let mut st = state();
        let narrow = screen_text(&st, 100, 36);
        let header = narrow
            .lines()
            .find(|l| l.contains("role"))
            .expect("a header line");
        // The agents' box is the right half: every word of its header is a whole header.
        let words: Vec<&str> = header
            .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
            .filter(|w| !w.is_empty())
            .collect();
        let known = ["role", "id", "state", "tasks", "distance", "eta", "alive"];
        let agents: Vec<&&str> = words.iter().filter(|w| !w.contains("grid")).collect();
        assert!(
            words.contains(&"role") && words.contains(&"state"),
            "{header}"
        );
        for w in agents {
            assert!(known.contains(w), "a cut header `{w}`: {header}");
        }
        let wide = screen_text(&st, 160, 36);
        let header = wide.lines().find(|l| l.contains("role")).unwrap();
        for h in ["role", "id", "state", "tasks", "distance", "eta", "alive"] {
            assert!(header.contains(h), "{h}: {header}");
        }
        assert!(wide.contains("q quits"), "{wide}");
        st.interactive = false;
        let headless = screen_text(&st, 160, 36);
        assert!(!headless.contains("q quits"), "{headless}");
        assert!(
            headless.contains("waiting for the first frame"),
            "{headless}"
        );
    }

    #[test]
    fn a_frame_shows_agents_tasks_board_and_events() {
        let mut st = state();
        let p = st.params.clone();
        let mut frames = Vec::new();
        hgmp_engine::run_inproc_observed(&p, |w| frames.push(hgmp_record::capture::frame(w)))
            .expect("a mission");
        let now = Instant::now();
        for f in frames.into_iter().take(400) {
            st.apply(f, Duration::from_micros(40), now);
        }
        let s = screen_text(&st, 140, 40);
        assert!(s.contains("tick 399 of 1000"), "{s}");
        assert!(s.contains("hunter"), "{s}");
        assert!(s.contains("gatherer"), "{s}");
        assert!(s.contains("H0") && s.contains("G1"), "{s}");
        assert!(s.contains("frame age 0.04 ms"), "{s}");
        assert!(
            st.agreements.is_empty() || s.contains("-> gatherer:"),
            "{s}"
        );
        assert!(!st.agreements.is_empty(), "400 ticks with some agreement");
    }
}
