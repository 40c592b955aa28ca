//! `hgmp watch --mission NAME`: a live terminal view of a running multi-process mission. The
//! viewer is a read-only observer process: it subscribes to the world's live feed
//! (`hgmp_shm::LiveFeed`) and never sends anything, so attaching or detaching it cannot change the
//! mission. `q` quits the viewer, not the mission. With `--connect` it watches a mission whose
//! world runs on another host, over Zenoh, as read-only: `hgmp-bridge watch` (`remote.rs`)
//! receives the frames and hands them over on a pipe.

use crate::Failure;
use anyhow::Context;
use clap::Args;
use hgmp_ipc::MissionEnv;
use hgmp_shm::LiveWatch;
use ratatui::Terminal;
use ratatui::backend::Backend;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind};
use std::path::PathBuf;
use std::time::{Duration, Instant};

mod remote;
mod state;
mod view;

pub use state::WatchState;
pub use view::screen_text;

#[derive(Args, Debug)]
pub struct WatchArgs {
    /// The mission to watch (started with `hgmp run --mission NAME` or `hgmp world --mission NAME`).
    #[arg(long)]
    pub mission: String,
    /// How long to wait for the mission to appear, in milliseconds.
    #[arg(long, default_value = "20000", value_name = "MS")]
    pub timeout_ms: u64,
    /// No terminal: when the mission ends (or after `--frames`), print the screen as text of
    /// this size (COLSxROWS) and exit. For scripts and tests.
    #[arg(long, value_name = "COLSxROWS")]
    pub headless: Option<String>,
    /// Headless: print the screen after this many frames instead of at the mission's end.
    #[arg(long, value_name = "N")]
    pub frames: Option<u64>,
    /// Also write the printed screen to this file (headless).
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// The world runs on another host: watch over Zenoh, connecting to this endpoint (the
    /// world's `--listen`; repeatable). Read-only: the watcher only subscribes.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A Zenoh JSON5 config file (TLS, ...); --connect adds to it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
}

/// Where the frames come from: this host's shared memory, or the world's host over Zenoh.
enum Feed {
    Local(LiveWatch),
    Remote(remote::RemoteFeed),
}

impl Feed {
    fn drain(&mut self) -> Result<Vec<hgmp_shm::LiveSample>, Failure> {
        match self {
            Feed::Local(w) => w.drain().map_err(|e| Failure::Run(e.into())),
            Feed::Remote(w) => w.drain(),
        }
    }

    /// Whether to stop watching: a signal (one host), or the world's token gone (another).
    fn over(&mut self) -> bool {
        match self {
            Feed::Local(w) => w.termination_requested(),
            Feed::Remote(w) => w.world_gone(),
        }
    }
}

fn parse_size(s: &str) -> Result<(u16, u16), Failure> {
    let bad = || Failure::Input(format!("--headless {s:?}: expected COLSxROWS, e.g. 120x40"));
    let (c, r) = s.split_once('x').ok_or_else(bad)?;
    let (c, r): (u16, u16) = (c.parse().map_err(|_| bad())?, r.parse().map_err(|_| bad())?);
    if c < 40 || r < 12 {
        return Err(Failure::Input(format!("--headless {s}: at least 40x12")));
    }
    Ok((c, r))
}

/// Take every frame received since the last call. Returns false once the mission is over (the
/// subscription is then dropped, so that the world can clean up without waiting for us).
fn pump(watch: &mut Option<Feed>, state: &mut WatchState) -> Result<(), Failure> {
    let Some(w) = watch else { return Ok(()) };
    let samples = w.drain()?;
    let now = Instant::now();
    for s in samples {
        if s.frame.is_empty() {
            state.finished = true;
            continue;
        }
        match hgmp_record::decode_frame(&s.frame) {
            Ok(f) if f.agents.len() == state.agents.len() => state.apply(f, s.latency, now),
            _ => tracing::warn!("ignored a live frame that does not fit the mission"),
        }
    }
    if state.finished || w.over() {
        *watch = None;
    }
    Ok(())
}

/// The mission file and the feed, on this host or (`--connect`) over Zenoh.
fn open(args: &WatchArgs, timeout: Duration) -> Result<(hgmp_ipc::MissionFile, Feed), Failure> {
    let env = MissionEnv::new(&args.mission).map_err(|e| Failure::Input(e.to_string()))?;
    if !args.connect.is_empty() || args.zenoh_config.is_some() {
        let (file, w) = remote::RemoteFeed::open(args, timeout)?;
        return Ok((file, Feed::Remote(w)));
    }
    let file = env
        .read_mission(timeout)
        .map_err(|e| Failure::Run(e.into()))?;
    let w = LiveWatch::open(&env, timeout).map_err(|e| Failure::Run(e.into()))?;
    Ok((file, Feed::Local(w)))
}

pub fn watch(args: WatchArgs) -> Result<(), Failure> {
    let timeout = Duration::from_millis(args.timeout_ms);
    let (file, feed) = open(&args, timeout)?;
    let params = file.mission().map_err(|e| Failure::Run(e.into()))?.params;
    let mut state = WatchState::new(&args.mission, params)?;
    let mut watch = Some(feed);
    if let Some(size) = &args.headless {
        let (cols, rows) = parse_size(size)?;
        state.interactive = false;
        let end = Instant::now() + Duration::from_secs(3600);
        while watch.is_some() && Instant::now() < end {
            pump(&mut watch, &mut state)?;
            if args.frames.is_some_and(|n| state.frames_received >= n) {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        drop(watch);
        let text = screen_text(&state, cols, rows);
        print!("{text}");
        if let Some(p) = &args.out {
            std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
        }
        return Ok(());
    }
    let mut terminal = ratatui::init();
    let result = run_terminal(&mut terminal, &mut watch, &mut state);
    ratatui::restore();
    result
}

fn run_terminal<B: Backend>(
    terminal: &mut Terminal<B>,
    watch: &mut Option<Feed>,
    state: &mut WatchState,
) -> Result<(), Failure> {
    loop {
        pump(watch, state)?;
        terminal
            .draw(|f| state.render(f))
            .context("drawing the terminal")?;
        if event::poll(Duration::from_millis(50)).context("reading the terminal")?
            && let Event::Key(k) = event::read().context("reading the terminal")?
            && k.kind == KeyEventKind::Press
            && matches!(k.code, KeyCode::Char('q') | KeyCode::Esc)
        {
            return Ok(());
        }
    }
}
