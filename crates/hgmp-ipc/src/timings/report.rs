//! The timing report: a whole mission's [`Book`] as percentiles (microseconds), the slowest
//! agents, ticks per second and the start-up broken down.

use super::{Book, Hist};
use serde::{Deserialize, Serialize};

/// The version of the timing report's layout.
pub(crate) const TIMINGS_VERSION: u32 = 1;

/// How many of the slowest agents the report names.
const SLOWEST: usize = 5;

/// One histogram's figures, in microseconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub name: String,
    pub count: u64,
    pub mean_us: f64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

impl Row {
    fn of(name: &str, h: &Hist) -> Row {
        let us = |ns: u64| ns as f64 / 1e3;
        let q = |q: f64| us(h.0.value_at_quantile(q));
        Row {
            name: name.to_owned(),
            count: h.0.len(),
            mean_us: h.0.mean() / 1e3,
            p50_us: q(0.5),
            p90_us: q(0.9),
            p99_us: q(0.99),
            p999_us: q(0.999),
            max_us: us(h.0.max()),
        }
    }
}

/// Where the time before the first tick went, in milliseconds (each `None` when the process
/// that marks it was not there, e.g. no launcher for `hgmp world` started by hand).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Startup {
    /// From `hgmp run` to the last agent process spawned.
    pub spawn_ms: Option<f64>,
    /// From the last spawn (or the world's start) to the last agent joined.
    pub join_ms: Option<f64>,
    /// From the last join to the end of tick 1.
    pub first_tick_ms: Option<f64>,
    /// From `hgmp run` (or the world's start) to the end of tick 1.
    pub total_ms: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimingReport {
    pub timings_version: u32,
    pub ticks: u64,
    /// From the end of tick 1 to the end of the last tick.
    pub ticks_per_s: Option<f64>,
    pub startup: Startup,
    /// Each phase's barrier: from the phase's signal to the last reply (the world).
    pub phases: Vec<Row>,
    /// Send-to-handled latency by kind of message.
    pub messages: Vec<Row>,
    /// The agents whose replies came last, by their p99 reply time within the barriers.
    pub slowest_agents: Vec<Row>,
    /// Each tick, from the end of the one before.
    pub tick: Option<Row>,
}

/// The phases in the order of a tick (SPEC section 7).
const PHASES: [&str; 5] = ["observe", "announce", "ready", "negotiate", "move"];

impl TimingReport {
    pub fn from_book(book: &Book) -> TimingReport {
        let rows = |prefix: &str| -> Vec<Row> {
            book.hists
                .iter()
                .filter_map(|(k, h)| k.strip_prefix(prefix).map(|n| Row::of(n, h)))
                .collect()
        };
        let mut phases = rows("phase/");
        phases.sort_by_key(|r| {
            PHASES
                .iter()
                .position(|p| *p == r.name)
                .unwrap_or(PHASES.len())
        });
        let mut agents = rows("agent/");
        agents.sort_by(|a, b| b.p99_us.total_cmp(&a.p99_us).then(a.name.cmp(&b.name)));
        agents.truncate(SLOWEST);
        let tick = book.hists.get("tick").map(|h| Row::of("tick", h));
        let ms = |a: &str, b: &str| -> Option<f64> {
            let (a, b) = (book.marks.get(a)?, book.marks.get(b)?);
            Some(b.saturating_sub(*a) as f64 / 1e6)
        };
        let origin = if book.marks.contains_key("launch") {
            "launch"
        } else {
            "world_start"
        };
        let spawned = if book.marks.contains_key("spawned") {
            "spawned"
        } else {
            "world_start"
        };
        let ticks = tick.as_ref().map_or(0, |t| t.count + 1);
        let ticks_per_s = ms("first_tick", "last_tick")
            .filter(|&m| m > 0.0)
            .map(|m| (ticks.saturating_sub(1)) as f64 / (m / 1e3));
        TimingReport {
            timings_version: TIMINGS_VERSION,
            ticks,
            ticks_per_s,
            startup: Startup {
                spawn_ms: ms("launch", "spawned"),
                join_ms: ms(spawned, "joined"),
                first_tick_ms: ms("joined", "first_tick"),
                total_ms: ms(origin, "first_tick"),
            },
            phases,
            messages: rows("message/"),
            slowest_agents: agents,
            tick,
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a timing report serializes") + "\n"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_orders_phases_names_the_slowest_and_breaks_down_the_start() {
        let mut b = Book::default();
        for (name, ns) in [
            ("phase/move", 5_000),
            ("phase/observe", 9_000),
            ("phase/negotiate", 2_000),
            ("agent/hunter:0", 1_000),
            ("agent/gatherer:1", 50_000),
            ("agent/gatherer:0", 3_000),
            ("message/step", 4_000),
        ] {
            b.record(name, ns);
        }
        for _ in 0..9 {
            b.record("tick", 1_000_000);
        }
        for (m, at) in [
            ("launch", 0u64),
            ("spawned", 40_000_000),
            ("world_start", 10_000_000),
            ("joined", 90_000_000),
            ("first_tick", 91_000_000),
            ("last_tick", 100_000_000),
        ] {
            b.marks.insert(m.into(), at);
        }
        let r = TimingReport::from_book(&b);
        let names: Vec<_> = r.phases.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["observe", "negotiate", "move"]);
        assert_eq!(r.slowest_agents[0].name, "gatherer:1");
        assert_eq!(r.messages[0].name, "step");
        assert_eq!(r.ticks, 10);
        // 9 ticks in 9 ms.
        assert!((r.ticks_per_s.unwrap() - 1000.0).abs() < 1.0);
        assert_eq!(r.startup.spawn_ms, Some(40.0));
        assert_eq!(r.startup.join_ms, Some(50.0));
        assert_eq!(r.startup.first_tick_ms, Some(1.0));
        assert_eq!(r.startup.total_ms, Some(91.0));
        let p = &r.phases[0];
        assert!((p.p50_us - 9.0).abs() < 0.01 && p.count == 1);
    }

    #[test]
    fn without_a_launcher_the_start_counts_from_the_world() {
        let mut b = Book::default();
        b.marks.insert("world_start".into(), 1_000_000);
        b.marks.insert("joined".into(), 3_000_000);
        b.marks.insert("first_tick".into(), 4_000_000);
        let r = TimingReport::from_book(&b);
        assert_eq!(r.startup.spawn_ms, None);
        assert_eq!(r.startup.join_ms, Some(2.0));
        assert_eq!(r.startup.total_ms, Some(3.0));
        assert_eq!(r.ticks_per_s, None);
    }
}
