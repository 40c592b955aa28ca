//! `hgmp replay FILE.hgr`: read a recording; print its report (`--summary`, the default), check
//! it against a re-simulation (`--verify`), draw it (`--gif`, `--png-tick`).

use crate::{Failure, summary};
use anyhow::Context;
use clap::Args;
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use hgmp_engine::alloc::Registry;
use hgmp_record::Recording;
use hgmp_record::draw::{self, Style};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The recording (written by `hgmp run --record FILE.hgr`).
    pub file: PathBuf,
    /// Re-simulate the mission from the header, playing what the recording says happened to
    /// its agents (faults, losses, rejoins, planned or not), and check every recorded frame,
    /// field by field (and the final report), against the re-simulation; exit code 1 at the
    /// first tick that differs, naming the field, and for a recording cut short (saying how
    /// many ticks matched).
    #[arg(long)]
    pub verify: bool,
    /// Write what happened to the agents as a config file: the mission's parameters and a
    /// `[[faults]]` entry for every fault, loss and rejoin, at its tick (a map beside it, with
    /// the extension .map). `hgmp run --transport inproc --config FAULTS.toml` runs it again.
    #[arg(long, value_name = "FAULTS.toml")]
    pub faults_out: Option<PathBuf>,
    /// Print the recorded report without re-simulating (the default when nothing else is asked).
    #[arg(long)]
    pub summary: bool,
    /// Write the recorded JSON report to this file (`-`: standard output, and what else is said
    /// to standard error).
    #[arg(long, value_name = "PATH|-")]
    pub json: Option<PathBuf>,
    /// Draw the mission as an animated GIF.
    #[arg(long, value_name = "OUT.gif")]
    pub gif: Option<PathBuf>,
    /// GIF: one frame every K ticks.
    #[arg(long, value_name = "K", default_value = "10", value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// Pixels per tile.
    #[arg(long, value_name = "S", default_value = "6", value_parser = clap::value_parser!(u32).range(1..=32))]
    pub scale: u32,
    /// GIF: hundredths of a second per frame.
    #[arg(long, value_name = "CS", default_value = "8")]
    pub delay: u16,
    /// Do not draw the negotiation's messages (drawn only on an imperfect network: lines while
    /// a message is on its way, marks where one was lost or out of range).
    #[arg(long)]
    pub no_messages: bool,
    /// Draw tick T (from 0) as a PNG: `--png-tick T OUT.png`.
    #[arg(long, num_args = 2, value_names = ["T", "OUT.png"])]
    pub png_tick: Vec<String>,
}

pub fn replay(args: ReplayArgs, registry: &Registry) -> Result<(), Failure> {
    let png = args.png_tick.get(1).map(std::path::Path::new);
    let map_out = args.faults_out.as_ref().map(|p| p.with_extension("map"));
    crate::outputs::check_outputs(
        &crate::outputs::Outputs::default()
            .file("--json", args.json.as_deref())
            .file("--gif", args.gif.as_deref())
            .file("--png-tick", png)
            .file("--faults-out", args.faults_out.as_deref())
            .input("the recording", Some(&args.file)),
    )?;
    let rec = Recording::read_file(&args.file).map_err(|e| match e {
        // "reading PATH: ..." names the file already.
        hgmp_record::RecordError::Io { .. } => Failure::Input(e.to_string()),
        e => Failure::Input(format!("{}: {e}", args.file.display())),
    })?;
    let style = Style {
        scale: args.scale,
        every: args.every,
        delay_cs: args.delay,
        messages: !args.no_messages,
    };
    let nothing_else = !args.verify
        && args.gif.is_none()
        && args.png_tick.is_empty()
        && args.json.is_none()
        && args.faults_out.is_none();
    if args.verify || args.gif.is_some() || !args.png_tick.is_empty() {
        resimulable(&rec, &args.file, registry)?;
    }
    let stdout = crate::outputs::any_stdout(&[args.json.as_deref()]);
    let say = |text: &str| crate::outputs::say(text, stdout);
    say(&format!("{}\n", describe(&rec)));
    if let Some(why) = &rec.cut_short {
        eprintln!("note: {why}");
    }
    if args.summary || nothing_else {
        say(&summarise(&rec)?);
    }
    if let Some(path) = &args.json {
        let Some(end) = &rec.end else {
            return Err(Failure::Input(format!(
                "{}: no report in the recording (it was cut short)",
                args.file.display()
            )));
        };
        crate::outputs::write_report(path, &end.report_json)?;
    }
    if let (Some(path), Some(map)) = (&args.faults_out, &map_out) {
        say(&write_faults(&rec, path, map)?);
    }
    if args.verify {
        verify(&rec, registry, &say)?;
    }
    if (args.gif.is_some() || !args.png_tick.is_empty())
        && style.shows_messages(&rec)
        && let Some(tick) = draw::messages::Messages::new(&rec).stop()
    {
        eprintln!(
            "note: {}; messages are drawn only before that tick",
            untrusted(&rec, tick)
        );
    }
    if let Some(path) = &args.gif {
        let start = Instant::now();
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let frames = draw::gif_in(&rec, &style, registry, std::io::BufWriter::new(file))
            .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", path.display())))?;
        let (w, h) = style.size_of(&rec);
        let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        say(&format!(
            "wrote {}: {frames} frames, {w}x{h} pixels, {} KiB, in {:.2} s\n",
            path.display(),
            bytes / 1024,
            start.elapsed().as_secs_f64()
        ));
    }
    if let [tick, out] = &args.png_tick[..] {
        let tick: u32 = tick
            .parse()
            .map_err(|_| Failure::Input(format!("--png-tick: {tick:?} is not a tick number")))?;
        let path = PathBuf::from(out);
        let file =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        draw::png_in(&rec, tick, &style, registry, std::io::BufWriter::new(file)).map_err(|e| {
            match e {
                hgmp_record::RecordError::Draw(m) if m.contains("not in the recording") => {
                    Failure::Input(m)
                }
                e => Failure::Run(anyhow::anyhow!("{}: {e}", path.display())),
            }
        })?;
        say(&format!("wrote {}: tick {tick}\n", path.display()));
    }
    Ok(())
}

/// One line about the recording.
fn describe(rec: &Recording) -> String {
    let h = &rec.header;
    let p = &rec.params;
    format!(
        "recording: format {}, protocol {}, hgmp {}, {} transport, {} scheme, {}x{}, {} agents, \
         seed {}, {} of {} ticks{}",
        h.format_version,
        h.protocol_version,
        h.hgmp_version,
        h.transport,
        p.scheme.name(),
        p.grid_width,
        p.grid_height,
        h.agents.len(),
        h.seed,
        rec.frames.len(),
        p.iterations,
        if rec.end.is_some() {
            ", complete"
        } else {
            ", cut short"
        }
    )
}

/// The recorded report; for a recording cut short, what its last frame says.
fn summarise(rec: &Recording) -> Result<String, Failure> {
    if let Some(end) = &rec.end {
        let report = hgmp_engine::output::from_json(&end.report_json)
            .map_err(|e| Failure::Input(format!("the recorded report is not readable: {e}")))?;
        return Ok(summary::render(&rec.params, &report));
    }
    let Some(f) = rec.frames.last() else {
        return Ok("no tick was recorded\n".into());
    };
    let mut t = Table::new();
    t.load_style(UTF8_FULL_CONDENSED);
    t.set_header(["role", "id", "alive", "tasks", "cost", "distance", "eta"]);
    for (a, r) in f.agents.iter().zip(&rec.header.agents) {
        let eta = hgmp_model::metrics::effectiveness(a.tasks, a.cost);
        t.add_row([
            r.role.name().to_string(),
            r.index.to_string(),
            if a.alive { "yes" } else { "lost" }.to_string(),
            a.tasks.to_string(),
            format!("{:.1}", a.cost),
            format!("{:.1}", a.distance),
            format!("{eta:.4}"),
        ]);
    }
    Ok(format!(
        "{t}\nat the last recorded tick {}: gathered {}, agreements {}, eta_t {:.4}\n",
        f.tick, f.gathered_total, f.agreements_total, f.eta_t
    ))
}

/// A re-simulation needs the recorded allocator: a user's is in the registry of the executable
/// that ran the mission (its own binary, built on `hgmp::main_with`), not in plain `hgmp`'s.
fn resimulable(rec: &Recording, file: &Path, registry: &Registry) -> Result<(), Failure> {
    registry.check(&rec.params).map_err(|e| {
        let name = rec.params.allocator.name();
        Failure::Input(format!(
            "{}: recorded with allocator = {name:?}, which this executable cannot re-simulate \
             ({e}); a user's allocator replays with the executable that registered it (the \
             user's binary built on hgmp::main_with): `THAT-BINARY replay --verify {}`",
            file.display(),
            file.display()
        ))
    })
}

/// Why a re-simulation cannot follow the recorded mission for sure from `tick` on.
fn untrusted(rec: &Recording, tick: u32) -> String {
    if rec.header.format_version < 4 {
        format!(
            "the mission lost an agent in tick {tick}, and a recording of format {} does not \
             say where in the tick, so a re-simulation may differ from there",
            rec.header.format_version
        )
    } else {
        format!(
            "an agent missed a phase deadline in tick {tick} (what it did late is not in the \
             recording), so a re-simulation may differ from there"
        )
    }
}

/// `--faults-out`: what happened to the agents as a config file (and its map beside it).
fn write_faults(
    rec: &Recording,
    path: &std::path::Path,
    map: &std::path::Path,
) -> Result<String, Failure> {
    let map_name = map
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let (text, n) = hgmp_record::faults_out::config(rec, &map_name);
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    if let Some(m) = hgmp_config::write::map_text(&rec.params) {
        std::fs::write(map, m).with_context(|| format!("writing {}", map.display()))?;
    }
    Ok(format!(
        "wrote {}: the mission and {n} faults\n",
        path.display()
    ))
}

fn verify(rec: &Recording, registry: &Registry, say: &impl Fn(&str)) -> Result<(), Failure> {
    let start = Instant::now();
    let v = hgmp_record::replay::verify_in(rec, registry).map_err(|e| Failure::Run(e.into()))?;
    let secs = start.elapsed().as_secs_f64();
    if let Some(tick) = v.untrusted_from {
        eprintln!("note: {}", untrusted(rec, tick));
    }
    if let Some(m) = v.first_mismatch {
        return Err(Failure::Run(anyhow::anyhow!(
            "tick {} differs from the re-simulation: {} (digests: recorded {:016x}, \
             re-simulated {:016x}; {} ticks compared)",
            m.tick,
            m.what,
            m.recorded,
            m.replayed,
            v.ticks
        )));
    }
    if v.report_matches == Some(false) {
        return Err(Failure::Run(anyhow::anyhow!(
            "every tick matches, but the re-simulated report differs from the recorded one at \
             {}",
            v.report_difference.as_deref().unwrap_or("?")
        )));
    }
    // A recording cut short (its writer killed, its file truncated) verifies only what it has:
    // not the mission.
    if rec.end.is_none() {
        return Err(Failure::Run(anyhow::anyhow!(
            "the recording is cut short: {} of {} ticks verified (they match the \
             re-simulation), the rest and the report are not in it",
            v.ticks,
            rec.params.iterations
        )));
    }
    say(&format!(
        "verified: {} ticks match the re-simulation{} ({:.2} s, {:.0} ticks/s)\n",
        v.ticks,
        if v.report_matches == Some(true) {
            ", and so does the report"
        } else {
            ""
        },
        secs,
        v.ticks as f64 / secs.max(1e-9)
    ));
    Ok(())
}
