//! The files a mission writes (`--json`, `--csv`, `--digests`, `--record`) and its pace
//! (`--pace-ms`): the same flags on `hgmp run` and `hgmp world`, which a launcher hands on to
//! its world process.

use crate::Failure;
use crate::outputs::Outputs;
use anyhow::Context;
use clap::Args;
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use std::path::{Path, PathBuf};

#[derive(Args, Debug, Clone, Default)]
pub struct ReportFiles {
    /// Write the full report as JSON to this file (`-`: standard output, and the summary to
    /// standard error).
    #[arg(long, value_name = "PATH|-")]
    pub json: Option<PathBuf>,
    /// Write one CSV row per agent to this file (`-`: standard output).
    #[arg(long, value_name = "PATH|-")]
    pub csv: Option<PathBuf>,
    /// Write the world's digest after every tick to this file (`tick digest`, one per line), to
    /// compare two runs or two transports tick by tick (`-`: standard output).
    #[arg(long, value_name = "PATH|-")]
    pub digests: Option<PathBuf>,
    /// Write a recording of the mission to this file (`.hgr`): a header and one frame per tick,
    /// flushed as the mission runs (`hgmp replay` reads it; docs/recording.md describes it).
    /// With `ipc` the world process writes it.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Make each tick last at least this many milliseconds (ipc), to watch a mission with
    /// `hgmp watch`; it changes nothing in the mission's results.
    #[arg(long, value_name = "MS", value_parser = clap::value_parser!(u64).range(0..=5000))]
    pub pace_ms: Option<u64>,
    /// Write where the mission's time went to this file (JSON), or `-` for a table after the
    /// summary: each phase's barrier, each kind of message from sent to handled (HdrHistogram
    /// percentiles), the slowest agents, ticks per second, the start-up. Beside the report,
    /// never in it (docs/timings.md); in-process only the ticks.
    #[arg(long, value_name = "PATH|-")]
    pub timings: Option<PathBuf>,
}

impl ReportFiles {
    /// `outputs` with these files added, to be checked before the mission starts.
    pub fn outputs<'a>(&'a self, outputs: Outputs<'a>) -> Outputs<'a> {
        outputs
            .file("--json", self.json.as_deref())
            .file("--csv", self.csv.as_deref())
            .file("--digests", self.digests.as_deref())
            .file("--record", self.record.as_deref())
            .file("--timings", self.timings.as_deref())
    }

    /// Whether a report goes to standard output (`-`): then the summary goes to standard error.
    pub fn to_stdout(&self) -> bool {
        crate::outputs::any_stdout(&[
            self.json.as_deref(),
            self.csv.as_deref(),
            self.digests.as_deref(),
            self.timings.as_deref(),
        ])
    }

    /// The same flags for a world process. The world runs in this directory too, but an
    /// absolute path says which file for sure.
    pub fn world_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        let files = [
            ("--record", &self.record),
            ("--json", &self.json),
            ("--csv", &self.csv),
            ("--digests", &self.digests),
        ];
        for (flag, path) in files {
            // Standard output is the launcher's, which writes those reports itself.
            if let Some(path) = path.as_ref().filter(|p| !crate::outputs::is_stdout(p)) {
                let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
                out.extend([flag.to_string(), path.display().to_string()]);
            }
        }
        if let Some(ms) = self.pace_ms {
            out.extend(["--pace-ms".to_string(), ms.to_string()]);
        }
        if let Some(path) = &self.timings {
            let path = crate::timings::world_arg(path);
            out.extend(["--timings".to_string(), path.display().to_string()]);
        }
        out
    }

    /// Write the report files asked for: the digests, the JSON and the CSV report.
    pub fn write(&self, params: &Params, report: &Report, digests: &str) -> Result<(), Failure> {
        if let Some(path) = &self.digests {
            write(path, digests)?;
        }
        if let Some(path) = &self.json {
            write(path, &hgmp_engine::output::to_json(params, report))?;
        }
        if let Some(path) = &self.csv {
            let text = hgmp_engine::output::to_csv(report).context("formatting the CSV")?;
            write(path, &text)?;
        }
        Ok(())
    }
}

fn write(path: &Path, text: &str) -> Result<(), Failure> {
    crate::outputs::write_report(path, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_world_gets_absolute_paths_and_the_pace() {
        let files = ReportFiles {
            json: Some("r.json".into()),
            record: Some("/tmp/m.hgr".into()),
            pace_ms: Some(40),
            ..Default::default()
        };
        let args = files.world_args();
        assert_eq!(args[0..2], ["--record", "/tmp/m.hgr"]);
        assert_eq!(args[2], "--json");
        assert!(Path::new(&args[3]).is_absolute() && args[3].ends_with("r.json"));
        assert_eq!(args[4..], ["--pace-ms", "40"]);
        let dash = ReportFiles {
            json: Some("-".into()),
            csv: Some("r.csv".into()),
            ..Default::default()
        };
        let args = dash.world_args();
        assert_eq!(
            args[0], "--csv",
            "standard output is the launcher's: {args:?}"
        );
        assert_eq!(args.len(), 2);
        assert!(dash.to_stdout() && !files.to_stdout());
    }
}
