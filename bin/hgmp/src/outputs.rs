//! What a command will write, checked before anything runs: every output file (`--json`,
//! `--csv`, `--digests`, `--record`, `--junit`) must be a file name in a folder that exists,
//! not a folder itself, writable, and no two outputs (nor an output and an input, such as the
//! config file) may be the same file; every log or output folder (`--log-dir`, `--out`) must
//! be a folder or creatable as one. Paths are compared absolute and normalised (symbolic links and
//! `..` resolved), so `x.json` and `./sub/../x.json` are one file. A report flag (`--json`,
//! `--csv`, `--digests`, `--timings`, `--junit`) takes `-` for standard output, one at a time;
//! what the command says besides then goes to standard error.

use crate::Failure;
use std::fs::{self, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

/// The outputs of one command: `(flag, path)` of each file and folder it writes, and the files
/// it reads (which it must not overwrite).
#[derive(Default)]
pub struct Outputs<'a> {
    pub files: Vec<(&'static str, &'a Path)>,
    pub dirs: Vec<(&'static str, &'a Path)>,
    pub inputs: Vec<(&'static str, &'a Path)>,
}

impl<'a> Outputs<'a> {
    /// Add the output file of `flag`, if it is given.
    pub fn file(mut self, flag: &'static str, path: Option<&'a Path>) -> Self {
        self.files.extend(path.map(|p| (flag, p)));
        self
    }

    /// Add the output folder of `flag`, if it is given.
    pub fn dir(mut self, flag: &'static str, path: Option<&'a Path>) -> Self {
        self.dirs.extend(path.map(|p| (flag, p)));
        self
    }

    /// Add a file the command reads, if it is given.
    pub fn input(mut self, what: &'static str, path: Option<&'a Path>) -> Self {
        self.inputs.extend(path.map(|p| (what, p)));
        self
    }
}

/// The flags whose `-` is standard output: the reports.
const STDOUT_FLAGS: [&str; 5] = ["--json", "--csv", "--digests", "--timings", "--junit"];

/// `-`: standard output, not a file.
pub fn is_stdout(path: &Path) -> bool {
    path == Path::new("-")
}

/// Whether one of `paths` is standard output (then the command's other words go to standard
/// error: [`say`]).
pub fn any_stdout(paths: &[Option<&Path>]) -> bool {
    paths.iter().flatten().any(|p| is_stdout(p))
}

/// Write the report `text` to `path`, or to standard output for `-`.
pub fn write_report(path: &Path, text: &str) -> Result<(), Failure> {
    if is_stdout(path) {
        crate::say_out(text);
        return Ok(());
    }
    fs::write(path, text)
        .map_err(|e| Failure::Run(anyhow::anyhow!("writing {}: {e}", path.display())))
}

/// What a command says for the user: on standard output, or on standard error when standard
/// output carries a report.
pub fn say(text: &str, report_on_stdout: bool) {
    if report_on_stdout {
        crate::say_err(format_args!("{}", text.trim_end_matches('\n')));
    } else {
        crate::say_out(text);
    }
}

fn refuse(flag: &str, path: &Path, why: impl std::fmt::Display) -> Failure {
    Failure::Input(format!("{flag} {}: {why}", path.display()))
}

/// What a path that exists is, if it is not a regular file or a folder.
fn kind(meta: &fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a file"
    }
}

/// `path` absolute, with its folder's symbolic links and `..` resolved; the file itself too if
/// it exists. The folder must exist.
fn normalised(flag: &str, path: &Path) -> Result<PathBuf, Failure> {
    if let Ok(p) = fs::canonicalize(path) {
        return Ok(p);
    }
    let name = match path.file_name() {
        Some(n) if !path.as_os_str().to_string_lossy().ends_with('/') => n,
        _ => return Err(refuse(flag, path, "not a file name")),
    };
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match fs::metadata(parent) {
        Ok(m) if m.is_dir() => {}
        Ok(m) => {
            return Err(refuse(
                flag,
                path,
                format!("{} is {}, not a folder", parent.display(), kind(&m)),
            ));
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(refuse(
                flag,
                path,
                format!("the folder {} does not exist", parent.display()),
            ));
        }
        Err(e) => return Err(refuse(flag, path, e)),
    }
    let parent = fs::canonicalize(parent).map_err(|e| refuse(flag, path, e))?;
    Ok(parent.join(name))
}

/// An output file: not a folder, and writable (tried without changing it: an existing file is
/// opened to append nothing, a new one created and removed).
fn check_file(flag: &str, path: &Path) -> Result<PathBuf, Failure> {
    let full = normalised(flag, path)?;
    match fs::metadata(&full) {
        Ok(m) if m.is_dir() => Err(refuse(flag, path, "is a folder: give a file name")),
        Ok(m) if blocks(&m) => Err(refuse(
            flag,
            path,
            format!("is {}: give a regular file", kind(&m)),
        )),
        Ok(_) => OpenOptions::new()
            .append(true)
            .open(&full)
            .map(|_| full.clone())
            .map_err(|e| refuse(flag, path, format!("cannot be written: {e}"))),
        Err(_) => {
            OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&full)
                .map_err(|e| refuse(flag, path, format!("cannot be created: {e}")))?;
            let _ = fs::remove_file(&full);
            Ok(full)
        }
    }
}

/// A FIFO or socket: writing to it would block or fail, and it keeps no report.
fn blocks(meta: &fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    meta.file_type().is_fifo() || meta.file_type().is_socket()
}

/// An output folder: one that exists, or can be created (it is, now); and writable.
fn check_dir(flag: &str, path: &Path) -> Result<PathBuf, Failure> {
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => {}
        Ok(m) => {
            return Err(refuse(flag, path, format!("is {}, not a folder", kind(&m))));
        }
        Err(_) => fs::create_dir_all(path)
            .map_err(|e| refuse(flag, path, format!("cannot create the folder: {e}")))?,
    }
    let probe = path.join(format!(".hgmp-write-check-{}", std::process::id()));
    OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(&probe)
        .map_err(|e| refuse(flag, path, format!("cannot write in the folder: {e}")))?;
    let _ = fs::remove_file(&probe);
    fs::canonicalize(path).map_err(|e| refuse(flag, path, e))
}

/// Check everything `outputs` names (see the module). The first problem is the error, naming
/// the flag and the path.
pub fn check_outputs(outputs: &Outputs<'_>) -> Result<(), Failure> {
    let mut seen: Vec<(&str, &Path, PathBuf)> = Vec::new();
    for &(what, path) in &outputs.inputs {
        if let Ok(full) = fs::canonicalize(path) {
            seen.push((what, path, full));
        }
    }
    let inputs = seen.len();
    let mut on_stdout: Option<&str> = None;
    for &(flag, path) in &outputs.files {
        if is_stdout(path) {
            if !STDOUT_FLAGS.contains(&flag) {
                return Err(refuse(
                    flag,
                    path,
                    format!(
                        "standard output takes only a report ({}): give a file",
                        STDOUT_FLAGS.join(", ")
                    ),
                ));
            }
            if let Some(other) = on_stdout {
                return Err(refuse(
                    flag,
                    path,
                    format!("{other} - goes to standard output already: give one of them a file"),
                ));
            }
            on_stdout = Some(flag);
            continue;
        }
        let full = check_file(flag, path)?;
        if let Some((i, (other, other_path, _))) =
            seen.iter().enumerate().find(|(_, s)| s.2 == full)
        {
            let why = if i < inputs {
                format!(
                    "is {other} {}: it would be overwritten",
                    other_path.display()
                )
            } else {
                format!(
                    "is the same file as {other} {}: give each output its own file",
                    other_path.display()
                )
            };
            return Err(refuse(flag, path, why));
        }
        seen.push((flag, path, full));
    }
    for &(flag, path) in &outputs.dirs {
        check_dir(flag, path)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(r: Result<(), Failure>) -> String {
        match r {
            Err(Failure::Input(m)) => m,
            Err(Failure::Run(e)) => panic!("not an input error: {e}"),
            Err(Failure::Degraded(m)) => panic!("not an input error: {m}"),
            Err(Failure::Quiet | Failure::QuietInput) => panic!("not an input error"),
            Ok(()) => panic!("accepted"),
        }
    }

    #[test]
    fn outputs_must_be_distinct_writable_files() {
        let dir = std::env::temp_dir().join(format!("hgmp-outputs-{}", std::process::id()));
        fs::create_dir_all(dir.join("sub")).unwrap();
        let a = dir.join("a.json");
        let same = dir.join("sub/../a.json");
        let config = dir.join("c.toml");
        fs::write(&config, "").unwrap();
        let csv = dir.join("a.csv");
        let ok = Outputs::default()
            .file("--json", Some(&a))
            .file("--csv", Some(&csv))
            .input("the config file", Some(&config));
        assert!(check_outputs(&ok).is_ok(), "distinct files");
        assert!(!a.exists(), "checking leaves no file behind");

        let twice = Outputs::default()
            .file("--record", Some(&a))
            .file("--json", Some(&same));
        assert_eq!(
            message(check_outputs(&twice)),
            format!(
                "--json {}: is the same file as --record {}: give each output its own file",
                same.display(),
                a.display()
            )
        );
        let over_config = Outputs::default()
            .file("--json", Some(&config))
            .input("the config file", Some(&config));
        assert!(message(check_outputs(&over_config)).ends_with(&format!(
            "is the config file {}: it would be overwritten",
            config.display()
        )));
        let missing = dir.join("nope/x.json");
        assert_eq!(
            message(check_outputs(
                &Outputs::default().file("--csv", Some(&missing))
            )),
            format!(
                "--csv {}: the folder {} does not exist",
                missing.display(),
                dir.join("nope").display()
            )
        );
        let folder = dir.join("sub");
        assert!(
            message(check_outputs(
                &Outputs::default().file("--digests", Some(&folder))
            ))
            .ends_with("is a folder: give a file name")
        );
        let in_a_file = config.join("x.log");
        assert!(
            message(check_outputs(
                &Outputs::default().dir("--log-dir", Some(&in_a_file))
            ))
            .starts_with(&format!(
                "--log-dir {}: cannot create the folder",
                in_a_file.display()
            ))
        );
        assert_eq!(
            message(check_outputs(
                &Outputs::default().dir("--log-dir", Some(&config))
            )),
            format!("--log-dir {}: is a file, not a folder", config.display())
        );
        if Path::new("/dev/full").exists() {
            assert_eq!(
                message(check_outputs(
                    &Outputs::default().dir("--log-dir", Some(Path::new("/dev/full")))
                )),
                "--log-dir /dev/full: is a character device, not a folder"
            );
        }
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_dash_is_standard_output_for_one_report() {
        let dash = Path::new("-");
        let one = Outputs::default()
            .file("--json", Some(dash))
            .file("--timings", None);
        assert!(check_outputs(&one).is_ok());
        assert!(!Path::new("-").exists(), "no file named -");
        let two = Outputs::default()
            .file("--json", Some(dash))
            .file("--timings", Some(dash));
        assert_eq!(
            message(check_outputs(&two)),
            "--timings -: --json - goes to standard output already: give one of them a file"
        );
        let record = Outputs::default().file("--record", Some(dash));
        assert!(message(check_outputs(&record)).starts_with("--record -: standard output takes"));
        assert!(any_stdout(&[None, Some(dash)]));
        assert!(!any_stdout(&[None, Some(Path::new("x.json"))]));
    }
}
