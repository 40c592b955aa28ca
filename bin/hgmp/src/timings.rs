//! `--timings FILE` (a JSON timing report) or `--timings -` (a table after the summary):
//! where a mission's time went (`hgmp_ipc::timings`).

use crate::Failure;
use anyhow::Context;
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use hgmp_ipc::timings::{Book, Row, TimingReport};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// `-`: the table on standard output.
pub fn is_table(path: &Path) -> bool {
    path == Path::new("-")
}

/// The path to hand a world process: absolute, or `-`.
pub fn world_arg(path: &Path) -> PathBuf {
    if is_table(path) {
        return path.to_path_buf();
    }
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Write the report of `book` where `path` says.
pub fn write(path: &Path, book: &Book) -> Result<(), Failure> {
    let report = TimingReport::from_book(book);
    if is_table(path) {
        crate::say_out(&render(&report));
        return Ok(());
    }
    std::fs::write(path, report.to_json())
        .with_context(|| format!("writing the timings {}", path.display()))?;
    Ok(())
}

fn us(x: f64) -> String {
    if x >= 1_000.0 {
        format!("{:.2} ms", x / 1e3)
    } else {
        format!("{x:.1} us")
    }
}

fn table(title: &str, rows: &[Row]) -> Table {
    let mut t = Table::new();
    t.load_style(UTF8_FULL_CONDENSED);
    t.set_header(vec![
        title, "count", "mean", "p50", "p90", "p99", "p99.9", "max",
    ]);
    for r in rows {
        t.add_row(vec![
            r.name.clone(),
            r.count.to_string(),
            us(r.mean_us),
            us(r.p50_us),
            us(r.p90_us),
            us(r.p99_us),
            us(r.p999_us),
            us(r.max_us),
        ]);
    }
    t
}

/// The report as tables.
pub fn render(r: &TimingReport) -> String {
    let mut out = String::new();
    let ms = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.1} ms"));
    let s = &r.startup;
    let _ = writeln!(
        out,
        "timings: {} ticks, {} ticks/s; start-up {} (spawn {}, join {}, first tick {})",
        r.ticks,
        r.ticks_per_s.map_or("-".into(), |x| format!("{x:.0}")),
        ms(s.total_ms),
        ms(s.spawn_ms),
        ms(s.join_ms),
        ms(s.first_tick_ms),
    );
    let mut phases = r.phases.clone();
    phases.extend(r.tick.clone());
    if !phases.is_empty() {
        let _ = writeln!(out, "{}", table("phase (signal to last reply)", &phases));
    }
    if !r.messages.is_empty() {
        let _ = writeln!(out, "{}", table("message (sent to handled)", &r.messages));
    }
    if !r.slowest_agents.is_empty() {
        let _ = writeln!(
            out,
            "{}",
            table("slowest agents (reply)", &r.slowest_agents)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_every_section() {
        let mut b = Book::default();
        b.record("phase/observe", 12_000);
        b.record("message/offer", 3_000);
        b.record("agent/gatherer:0", 20_000_000);
        b.record("tick", 40_000);
        let text = render(&TimingReport::from_book(&b));
        for want in [
            "phase (signal",
            "observe",
            "offer",
            "gatherer:0",
            "20.00 ms",
            "12.0 us",
        ] {
            assert!(text.contains(want), "{want}: {text}");
        }
    }
}
