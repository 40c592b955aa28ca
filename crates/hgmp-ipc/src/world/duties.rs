//! What the world process does after each tick besides ticking the model: snapshots of the
//! report (so that a world killed mid-mission leaves what it measured, and for `hgmp
//! scenario`'s checks at a tick), the recording, the live feed for `hgmp watch`, pacing and
//! progress lines. None of it changes the mission: each duty reads the world and writes
//! elsewhere, and a duty that fails (a full disk, a closed pipe, no live feed) never ends it.

use super::live::LiveWorld;
use crate::launch::{Progress, partial_path, snapshot_path};
use crate::supervise::BlockKind;
use hgmp_model::world::World;
use hgmp_record::capture::Recorder;
use hgmp_shm::MissionEnv;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Ticks between two snapshots of the report, so that a world killed mid-mission leaves what
/// it measured (`PATH.partial` beside `--json PATH`, or a `partial` block to the launcher).
pub(crate) const SNAPSHOT_EVERY: u32 = 50;

/// Progress lines a mission prints at most (the launcher wakes for each one).
pub(crate) const PROGRESS_LINES: u32 = 100;

/// Where the world's reports go while the mission runs.
#[derive(Clone, Debug)]
pub enum Reports {
    /// To the launcher, as blocks on standard output (`hgmp world --launched`).
    Launcher,
    /// Beside the user's `--json PATH`: `PATH.partial` and `PATH.tick-T`.
    Files(PathBuf),
    /// Nowhere (no `--json`, no launcher).
    Nowhere,
}

/// A recording being written.
pub type FileRecorder = Recorder<BufWriter<File>>;

/// Every duty of the world process after a tick; [`WorldDuties::tick`] is the `on_tick` of
/// [`crate::world::serve`].
pub struct WorldDuties<P: Write> {
    reports: Reports,
    snapshot_at: Vec<u32>,
    recorder: Option<FileRecorder>,
    live: Option<(MissionEnv, LiveWorld)>,
    pace: Option<Pacer>,
    progress: Option<P>,
}

impl<P: Write> WorldDuties<P> {
    /// No duty yet: reports go to `reports`; add the others with the `with_*` methods.
    pub fn new(reports: Reports) -> Self {
        WorldDuties {
            reports,
            snapshot_at: Vec::new(),
            recorder: None,
            live: None,
            pace: None,
            progress: None,
        }
    }

    /// Also a full report after each of these ticks (`hgmp world --snapshot-at`).
    pub fn with_snapshots_at(mut self, ticks: Vec<u32>) -> Self {
        self.snapshot_at = ticks;
        self
    }

    /// Record every tick (`--record`); [`WorldDuties::finish`] hands the recorder back.
    pub fn with_recorder(mut self, recorder: Option<FileRecorder>) -> Self {
        self.recorder = recorder;
        self
    }

    /// Publish the live feed of the mission `env` for watchers.
    pub fn with_live_feed(mut self, env: MissionEnv) -> Self {
        self.live = Some((env, LiveWorld::default()));
        self
    }

    /// Make each tick last at least `every` (`--pace-ms`).
    pub fn with_pace(mut self, every: Option<Duration>) -> Self {
        self.pace = every.map(Pacer::new);
        self
    }

    /// Write [`Progress`] lines to `out` (`--progress`), at most [`PROGRESS_LINES`] and always
    /// the last tick's.
    pub fn with_progress(mut self, out: Option<P>) -> Self {
        self.progress = out;
        self
    }

    /// After tick `w.tick()`: every duty in turn.
    pub fn tick(&mut self, w: &World) {
        self.snapshots(w);
        if let Some(r) = &mut self.recorder {
            r.tick(w);
        }
        if let Some((env, live)) = &mut self.live {
            live.tick(env, w);
        }
        if let Some(p) = &mut self.pace {
            p.wait();
        }
        if let Some(out) = &mut self.progress {
            progress_line(out, w);
        }
    }

    /// The mission is over: the partial report is no longer needed (the final one is written
    /// by the caller); the recorder, if any, to be finished with the final report.
    pub fn finish(self) -> Option<FileRecorder> {
        if let Reports::Files(json) = &self.reports {
            let _ = std::fs::remove_file(partial_path(json));
        }
        self.recorder
    }

    fn snapshots(&self, w: &World) {
        if matches!(self.reports, Reports::Nowhere) {
            return;
        }
        if w.tick().is_multiple_of(SNAPSHOT_EVERY) {
            let mut r = w.report();
            r.complete = false;
            self.send(BlockKind::Partial, partial_path, w, &r);
        }
        if self.snapshot_at.contains(&w.tick()) {
            let mut r = w.report();
            r.complete = w.finished();
            let tick = w.tick();
            self.send(BlockKind::Snapshot(tick), |p| snapshot_path(p, tick), w, &r);
        }
    }

    fn send(
        &self,
        kind: BlockKind,
        path: impl Fn(&Path) -> PathBuf,
        w: &World,
        r: &hgmp_model::metrics::Report,
    ) {
        let text = hgmp_engine::output::to_json(w.params(), r);
        match &self.reports {
            Reports::Launcher => crate::supervise::say_block(kind, &text),
            Reports::Files(json) => write_atomically(&path(json), &text),
            Reports::Nowhere => {}
        }
    }
}

/// A progress line when one is due: every `iterations / PROGRESS_LINES` ticks and the last.
fn progress_line(out: &mut impl Write, w: &World) {
    let iterations = w.params().iterations;
    let every = (iterations / PROGRESS_LINES).max(1);
    if w.tick().is_multiple_of(every) || w.tick() == iterations {
        let m = w.report().mission;
        let p = Progress {
            tick: w.tick(),
            iterations,
            gathered: m.gathered,
            eta_t: m.eta_t,
        };
        // The reader (a launcher) may be gone: a closed pipe must not end the mission.
        let _ = writeln!(out, "{}", p.line());
        let _ = out.flush();
    }
}

/// Write `text` to `path` through a temporary file and a rename: a reader never sees half.
/// A failure is ignored: a snapshot is never worth failing a mission for.
pub(crate) fn write_atomically(path: &Path, text: &str) {
    let tmp = partial_path(&partial_path(path));
    if std::fs::write(&tmp, text).is_ok() {
        let _ = std::fs::rename(&tmp, path);
    }
}

/// Ticks that last at least a given time (wall clock: for watching, results unchanged).
struct Pacer {
    every: Duration,
    since: Instant,
}

impl Pacer {
    fn new(every: Duration) -> Self {
        Pacer {
            every,
            since: Instant::now(),
        }
    }

    fn wait(&mut self) {
        let end = self.since + self.every;
        let now = Instant::now();
        if now < end {
            std::thread::sleep(end - now);
        }
        self.since = Instant::now();
    }
}

#[cfg(test)]
#[path = "duties_tests.rs"]
mod tests;
