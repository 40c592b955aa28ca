//! `hgmp run --timings`: where a multi-process mission's time goes, measured on the user's own
//! mission, beside the byte-identical report and never inside it.
//!
//! Each process keeps a [`Book`] of HdrHistograms (nanoseconds) and start-up marks, behind the
//! [`Timings`] handle its runner hands to the code that records:
//! - the world: each phase's barrier (from the phase's signal to the last reply), each agent's
//!   reply time within those barriers, the send-to-handled latency of what agents send it
//!   (announcements, readiness, reports, steps, done), the time of each tick, and the marks of
//!   its start (`world_start`, `joined`, `first_tick`, `last_tick`);
//! - each agent: the latency of what it is sent (observations, board, phase signals; a
//!   gatherer the offers, calls for bids, awards and regrets; a hunter the replies and bids,
//!   and the round trip of each request);
//! - the launcher: `launch` and `spawned`.
//!
//! A message's send time is in its header (`Header::sent_ns`, the sender's
//! `CLOCK_MONOTONIC`, which every process of one host shares). Agents write their book into
//! the mission's directory when they leave, the world merges them and hands the whole book to
//! the launcher (or writes the report itself). With timings off (the default) nothing is read
//! from the clock and `sent_ns` is 0: the only cost is one look at the handle per message.

mod report;

pub use report::{Row, Startup, TimingReport};

use hdrhistogram::Histogram;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A process's measurements while timing is on: a handle that whoever runs (the world, an
/// agent, the launcher) makes and passes to the code that records; its clones share one book.
/// Off (the default) every call does nothing and [`Timings::stamp`] is 0.
#[derive(Clone, Debug, Default)]
pub struct Timings(Option<Arc<Mutex<Book>>>);

impl Timings {
    /// Measuring if `on` (the world with `--timings`, an agent whose mission file says so).
    pub fn new(on: bool) -> Self {
        Timings(on.then(Default::default))
    }

    /// Whether this handle measures.
    pub fn is_on(&self) -> bool {
        self.0.is_some()
    }

    fn with_book(&self, f: impl FnOnce(&mut Book)) {
        if let Some(b) = &self.0 {
            f(&mut b.lock().unwrap_or_else(|e| e.into_inner()));
        }
    }

    /// Record `ns` under `name`.
    pub fn record(&self, name: &str, ns: u64) {
        self.with_book(|b| b.record(name, ns));
    }

    /// A message of `kind` sent at `sent_ns` is handled now (see [`Book::handled`]).
    pub fn handled(&self, kind: &str, sent_ns: u64) {
        self.with_book(|b| b.handled(kind, sent_ns));
    }

    /// Mark `what` (see [`Book::mark`]).
    pub fn mark(&self, what: &str) {
        self.with_book(|b| b.mark(what));
    }

    /// Mark `what` as happening at `at` ([`now_ns`]), replacing an earlier mark.
    pub fn mark_at(&self, what: &str, at: u64) {
        self.with_book(|b| {
            b.marks.insert(what.to_owned(), at);
        });
    }

    /// The end of a tick: the first marks `first_tick`, each later one records the time since
    /// the one before as `tick`; `last` keeps the end of the last one (for the `last_tick`
    /// mark).
    pub fn tick_done(&self, last: &mut Option<u64>) {
        if !self.is_on() {
            return;
        }
        let now = now_ns();
        match *last {
            Some(prev) => self.record("tick", now.saturating_sub(prev)),
            None => self.mark("first_tick"),
        }
        *last = Some(now);
    }

    /// The book so far, emptied (empty when off).
    pub fn take(&self) -> Book {
        let mut out = Book::default();
        self.with_book(|b| out = std::mem::take(b));
        out
    }

    /// The send time for a message's header: [`now_ns`] when measuring, else 0.
    pub fn stamp(&self) -> u64 {
        if self.is_on() { now_ns() } else { 0 }
    }
}

/// This host's monotonic clock in nanoseconds (the same in every process of the host).
pub(crate) fn now_ns() -> u64 {
    match nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC) {
        Ok(t) => t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64,
        Err(_) => 0,
    }
}

/// The most a histogram records (longer times are recorded as this): 100 s.
const HIGHEST_NS: u64 = 100_000_000_000;

/// A histogram of nanoseconds, 3 significant digits.
#[derive(Clone, Debug)]
pub struct Hist(pub Histogram<u64>);

impl Default for Hist {
    fn default() -> Self {
        Hist(Histogram::new_with_bounds(1, HIGHEST_NS, 3).expect("valid histogram bounds"))
    }
}

impl Hist {
    pub fn record(&mut self, ns: u64) {
        self.0.saturating_record(ns.max(1));
    }
}

// On disk and on the launcher's channel: the recorded values and their counts.
impl Serialize for Hist {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let pairs: Vec<(u64, u64)> = self
            .0
            .iter_recorded()
            .map(|v| (v.value_iterated_to(), v.count_at_value()))
            .collect();
        pairs.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Hist {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let pairs = Vec::<(u64, u64)>::deserialize(d)?;
        let mut h = Hist::default();
        for (v, n) in pairs {
            h.0.saturating_record_n(v.clamp(1, HIGHEST_NS), n);
        }
        Ok(h)
    }
}

/// One process's measurements: histograms by name (`phase/NAME`, `message/KIND`,
/// `agent/ROLE:INDEX`, `tick`) and start-up marks ([`now_ns`] by name).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Book {
    pub hists: BTreeMap<String, Hist>,
    pub marks: BTreeMap<String, u64>,
}

impl Book {
    pub fn record(&mut self, name: &str, ns: u64) {
        match self.hists.get_mut(name) {
            Some(h) => h.record(ns),
            None => {
                let mut h = Hist::default();
                h.record(ns);
                self.hists.insert(name.to_owned(), h);
            }
        }
    }

    /// A message of `kind` sent at `sent_ns` is handled now (nothing if it carries no time).
    pub fn handled(&mut self, kind: &str, sent_ns: u64) {
        if sent_ns != 0 {
            let now = now_ns();
            self.record(&format!("message/{kind}"), now.saturating_sub(sent_ns));
        }
    }

    /// Mark `what` as happening now (the first time only).
    pub fn mark(&mut self, what: &str) {
        self.marks.entry(what.to_owned()).or_insert_with(now_ns);
    }

    /// Add another process's book to this one.
    pub fn merge(&mut self, other: Book) {
        for (name, h) in other.hists {
            match self.hists.get_mut(&name) {
                Some(mine) => {
                    let _ = mine.0.add(&h.0);
                }
                None => {
                    self.hists.insert(name, h);
                }
            }
        }
        for (what, at) in other.marks {
            self.marks.entry(what).or_insert(at);
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a book serializes")
    }

    pub fn from_json(text: &str) -> Result<Book, serde_json::Error> {
        serde_json::from_str(text)
    }
}

/// Where an agent leaves its book for the world: `DIR/timings/SLOT.json`.
pub(crate) fn agent_book_path(mission_dir: &Path, slot: u32) -> PathBuf {
    mission_dir.join("timings").join(format!("{slot}.json"))
}

/// Write an agent's book for the world (a failure is a warning: timings never fail a mission).
pub(crate) fn leave_book(mission_dir: &Path, slot: u32, book: &Book) {
    let path = agent_book_path(mission_dir, slot);
    let written = path
        .parent()
        .map_or(Ok(()), std::fs::create_dir_all)
        .and_then(|()| std::fs::write(&path, book.to_json()));
    if let Err(e) = written {
        tracing::warn!("could not leave the timings in {}: {e}", path.display());
    }
}

/// The books agents left in the mission's directory, merged into `book`. A book that does not
/// read is skipped with a warning (another process's file is input like any other).
pub(crate) fn gather_books(mission_dir: &Path, book: &mut Book) {
    let Ok(rd) = std::fs::read_dir(mission_dir.join("timings")) else {
        return;
    };
    let mut paths: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        let read = hgmp_config::files::read_text(&p, hgmp_config::files::CONFIG)
            .map_err(|e| e.to_string())
            .and_then(|t| Book::from_json(&t).map_err(|e| e.to_string()));
        match read {
            Ok(b) => book.merge(b),
            Err(e) => tracing::warn!("ignored the timings in {}: {e}", p.display()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_book_survives_its_json_and_merges() {
        let mut a = Book::default();
        for ns in [1_000, 2_000, 3_000, 1_000_000] {
            a.record("phase/observe", ns);
        }
        a.marks.insert("joined".into(), 5);
        let back = Book::from_json(&a.to_json()).unwrap();
        let h = &back.hists["phase/observe"].0;
        assert_eq!(h.len(), 4);
        assert_eq!(h.max(), a.hists["phase/observe"].0.max());
        let mut b = Book::default();
        b.record("phase/observe", 7_000);
        b.record("message/step", 9_000);
        b.marks.insert("joined".into(), 9);
        b.merge(back);
        assert_eq!(b.hists["phase/observe"].0.len(), 5);
        assert_eq!(b.hists["message/step"].0.len(), 1);
        // A mark keeps its first value.
        assert_eq!(b.marks["joined"], 9);
    }

    #[test]
    fn hostile_books_do_not_panic() {
        for text in [
            "",
            "{",
            "{\"hists\":{\"x\":[[0,1],[18446744073709551615,3]]},\"marks\":{}}",
        ] {
            let _ = Book::from_json(text);
        }
        let b =
            Book::from_json("{\"hists\":{\"x\":[[0,1],[18446744073709551615,3]]},\"marks\":{}}")
                .unwrap();
        assert_eq!(b.hists["x"].0.len(), 4);
    }

    #[test]
    fn the_clock_moves_and_stamps_are_zero_when_off() {
        let a = now_ns();
        let b = now_ns();
        assert!(a > 0 && b >= a);
        let off = Timings::default();
        assert_eq!(off.stamp(), 0);
        off.record("tick", 5);
        off.mark("joined");
        assert!(off.take().hists.is_empty());
        assert!(Timings::new(true).stamp() > 0);
    }

    #[test]
    fn clones_share_one_book_and_take_empties_it() {
        let t = Timings::new(true);
        let there = t.clone();
        there.record("phase/observe", 1_000);
        there.mark("joined");
        t.mark_at("joined", 7);
        let mut last = None;
        t.tick_done(&mut last);
        t.tick_done(&mut last);
        let b = t.take();
        assert_eq!(b.hists["phase/observe"].0.len(), 1);
        assert_eq!(b.hists["tick"].0.len(), 1);
        assert_eq!(b.marks["joined"], 7);
        assert!(b.marks.contains_key("first_tick"));
        assert!(there.take().hists.is_empty());
    }

    #[test]
    fn agents_books_are_gathered_from_the_mission_dir() {
        let dir = tempfile::tempdir().unwrap();
        let mut one = Book::default();
        one.record("message/offer", 4_000);
        leave_book(dir.path(), 3, &one);
        leave_book(dir.path(), 4, &one);
        std::fs::write(dir.path().join("timings/5.json"), "not json").unwrap();
        let mut all = Book::default();
        gather_books(dir.path(), &mut all);
        assert_eq!(all.hists["message/offer"].0.len(), 2);
    }
}
