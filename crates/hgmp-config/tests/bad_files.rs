//! Config files that are not config files, errors that name the file, no input that makes the
//! loader panic, and faults or restart rules that cannot fit the mission.

mod support;

use std::fs;
use std::path::{Path, PathBuf};

use hgmp_config::{ConfigError, load, parse};
use support::{check, scratch};

/// A config file is read like a map: a regular file of at most 1 MiB. `/dev/zero`, a FIFO
/// (which would block the open) or a directory is refused before anything is read.
#[test]
fn config_files_that_are_not_config_files() {
    let dir = scratch("not-configs");
    let big = dir.join("big.toml");
    fs::File::create(&big)
        .expect("create")
        .set_len((1 << 20) + 1)
        .expect("sparse file");
    let fifo = dir.join("fifo.toml");
    let made_fifo = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let mut cases = vec![
        (big, "it has 1048577 bytes; "),
        (dir.clone(), "it is a directory; "),
    ];
    if made_fifo {
        cases.push((fifo, "it is a FIFO; "));
    }
    for dev in ["/dev/zero", "/dev/urandom"] {
        if Path::new(dev).exists() {
            cases.push((PathBuf::from(dev), "it is a character device; "));
        }
    }
    for (path, needle) in cases {
        let e = load(&path, &[]).expect_err("not a config file");
        check(
            &path.display().to_string(),
            &e,
            &[
                &format!("cannot read {}: {needle}", path.display()),
                "a config file must be a regular file of at most 1 MiB (1048576 bytes)",
            ],
        );
        assert!(matches!(e, ConfigError::Read { .. }), "{e:?}");
    }
}

#[test]
fn load_names_the_file() {
    let dir = scratch("load");
    let path = dir.join("x.toml");
    fs::write(&path, "[gatherer]\nqueue = 0\n").expect("write");
    let e = load(&path, &[]).expect_err("queue 0");
    let expected = format!(
        "{}: `gatherer.queue` = 0 is out of range (allowed: 1..=10 with gatherer.ordering = \"optimal\")",
        path.display()
    );
    assert_eq!(e.to_string(), expected);

    fs::write(&path, "[grid]\nwidht = 5\n").expect("write");
    let e = load(&path, &[]).expect_err("typo");
    assert_eq!(
        e.to_string(),
        format!(
            "{}: unknown key `grid.widht` (did you mean `grid.width`?)",
            path.display()
        )
    );

    fs::write(&path, "[grid]\nwidth = 100\n\n[tasks\n").expect("write");
    let e = load(&path, &[]).expect_err("syntax");
    check(
        "syntax in a file",
        &e,
        &[&format!("{}: TOML parse error at line 4", path.display())],
    );

    let missing = dir.join("missing.toml");
    let e = load(&missing, &[]).expect_err("missing file");
    check(
        "missing file",
        &e,
        &[&format!("cannot read {}", missing.display())],
    );
    assert!(matches!(e, ConfigError::Read { .. }));

    // A relative map is found next to the config file, not in the current directory.
    fs::write(
        dir.join("m.map"),
        "type octile\nheight 2\nwidth 2\nmap\n..\n.x\n",
    )
    .expect("write");
    fs::write(&path, "[grid]\nmap = \"m.map\"\n[tasks]\ncount = 1\n").expect("write");
    let e = load(&path, &[]).expect_err("bad map");
    check(
        "map next to the file",
        &e,
        &[&format!(
            "{} line 6: row 2, column 2",
            dir.join("m.map").display()
        )],
    );
}

#[test]
fn no_input_panics() {
    let paper =
        fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/paper.toml"))
            .expect("paper.toml");
    let dir = scratch("no-panic");
    let chars: Vec<char> = paper.chars().collect();
    // Every prefix, and the text with each one character removed or replaced.
    for i in 0..chars.len() {
        let prefix: String = chars[..i].iter().collect();
        let _ = parse(&prefix, &dir, &[]);
        let removed: String = chars[..i].iter().chain(&chars[i + 1..]).collect();
        let _ = parse(&removed, &dir, &[]);
        for c in ['"', '[', '=', '0', '-', '\n', 'x', '.'] {
            let replaced: String = chars[..i]
                .iter()
                .chain(std::iter::once(&c))
                .chain(&chars[i + 1..])
                .collect();
            let _ = parse(&replaced, &dir, &[]);
        }
    }
    // Odd overrides.
    for o in [
        "",
        "=",
        "==",
        ".=1",
        "a.=1",
        ".a=1",
        "grid..width=1",
        "grid.width=[1,",
        "grid.width={",
        "\u{0}=\u{0}",
    ] {
        let _ = parse("", &dir, &[o.to_owned()]);
    }
    // Odd values for every key.
    for k in hgmp_config::keys() {
        for v in [
            "-9223372036854775808",
            "9223372036854775807",
            "1e308",
            "-0.0",
            "nan",
            "\"\"",
            "[]",
            "{}",
            "1979-05-27",
        ] {
            let _ = parse("", &dir, &[format!("{}={v}", k.name)]);
        }
    }
}

/// `[[faults]]` and `[[restart.agents]]` are checked against the mission as the overrides left
/// it: a fault that cannot fire (an agent the team does not have, a tick after the last) and a
/// restart rule for nobody are refused, not dropped.
#[test]
fn faults_and_restart_rules_must_fit_the_mission() {
    let dir = scratch("fault-fit");
    let text = "[[faults]]\nkind = \"kill\"\ntarget = \"gatherer:1\"\nat = 10\n\
                [[faults]]\nkind = \"stop\"\ntarget = \"hunter\"\nevery = 100\nuntil = 900\nduration = 5\n\
                [[restart.agents]]\ntarget = \"hunter:3\"\npolicy = \"always\"\n";
    hgmp_config::parse_mission(text, &dir, &[]).expect("fits the paper's mission");
    let cases: &[(&[&str], &str)] = &[
        (
            &["agents.gatherers=1"],
            "faults[0] (kill gatherer:1 at=10): target \"gatherer:1\" names an agent the mission \
             does not have: `agents.gatherers` = 1 (allowed: gatherer:0 to gatherer:0)",
        ),
        (
            &["mission.iterations=10"],
            "faults[0] (kill gatherer:1 at=10): `at` = 10 is after the mission: `at` must be at \
             most the mission's last tick, 9 (`mission.iterations` = 10)",
        ),
        (
            &["mission.iterations=500"],
            "faults[1] (stop hunter every=100 from=100 until=900 duration=5): `until` = 900 is \
             after the mission",
        ),
        (
            &["agents.hunters=3"],
            "restart.agents[0]: target \"hunter:3\" names an agent the mission does not have: \
             `agents.hunters` = 3 (allowed: hunter:0 to hunter:2)",
        ),
    ];
    for (overrides, says) in cases {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let e = hgmp_config::parse_mission(text, &dir, &o).expect_err(says);
        check(says, &e, &[says]);
        assert!(matches!(e, ConfigError::Fault { .. }), "{e:?}");
    }
    let p = parse("", &dir, &[]).expect("the paper");
    let e = hgmp_config::faults::parse_fault_for("kill gatherer:7 at=10", &p).unwrap_err();
    assert_eq!(
        e.to_string(),
        "--fault \"kill gatherer:7 at=10\": target \"gatherer:7\" names an agent the mission \
         does not have: `agents.gatherers` = 2 (allowed: gatherer:0 to gatherer:1)"
    );
}
