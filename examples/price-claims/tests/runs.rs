//! The example allocator runs in-process and as one process per agent, with the same bytes.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(dir: &Path, transport: &str, out: &str) -> Vec<u8> {
    let json = dir.join(out);
    let status = Command::new(env!("CARGO_BIN_EXE_price-claims"))
        .current_dir(repo())
        .env("HGMP_RUNTIME_DIR", dir.join("rt"))
        .stdin(Stdio::null())
        .args(["run", "-q", "--transport", transport, "--seed", "4"])
        .args([
            "--set",
            "allocator=\"price-claims\"",
            "--set",
            "mission.iterations=300",
        ])
        .arg("--json")
        .arg(&json)
        .status()
        .expect("the example runs");
    assert!(status.success(), "{transport}: {status}");
    std::fs::read(json).expect("its report")
}

#[test]
fn the_example_allocator_runs_in_process_and_as_processes_alike() {
    let dir = tempfile::tempdir().unwrap();
    let inproc = run(dir.path(), "inproc", "in.json");
    let ipc = run(dir.path(), "ipc", "ipc.json");
    assert_eq!(inproc, ipc, "the two transports differ");
    let report: serde_like::Report = serde_like::parse(&inproc);
    assert_eq!(report.allocator, "price-claims");
    assert!(report.gathered > 0, "it gathered nothing");
}

/// What the test reads of a report, without a JSON library of its own.
mod serde_like {
    pub struct Report {
        pub allocator: String,
        pub gathered: u64,
    }

    fn field<'a>(text: &'a str, key: &str) -> &'a str {
        let at = text
            .find(&format!("\"{key}\":"))
            .unwrap_or_else(|| panic!("no {key}"));
        let rest = &text[at + key.len() + 3..];
        let end = rest.find([',', '}', '\n']).unwrap_or(rest.len());
        rest[..end].trim().trim_matches('"')
    }

    pub fn parse(bytes: &[u8]) -> Report {
        let text = std::str::from_utf8(bytes).unwrap();
        Report {
            allocator: field(text, "allocator").to_owned(),
            gathered: field(text, "gathered").parse().unwrap(),
        }
    }
}
