//! Mutual TLS between the hosts (issue 13; support::netns): the world's host listens on
//! `tls/...` and asks every host that connects for a certificate of the mission's CA (Zenoh's
//! TLS transport, `enable_mtls`). A host without a certificate, or with one of another CA,
//! cannot join; the mission is unharmed and gives the bytes of the in-process run. The
//! certificates are made here with the `openssl` command (no network).
//!
//! Needs root, `ip`/`unshare` and `openssl`; otherwise it says loudly that it is skipped.

mod support;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};
use support::netns::{Hosts, assert_ok, assert_rt_clean, bounded, output, skip};
use support::{Mission, wait_with_watchdog, watchdog};

const MINUTE: Duration = Duration::from_secs(60);

fn openssl(dir: &Path, args: &[&str]) {
    let o = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("openssl runs");
    assert!(o.status.success(), "openssl {args:?}: {}", output(&o));
}

/// A CA `ca` (`ca.key`, `ca.crt`) in `dir`.
#[rustfmt::skip]
fn ca(dir: &Path, ca: &str) {
    openssl(
        dir,
        &[
            "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
            "-nodes", "-days", "2", "-subj", &format!("/CN={ca}"),
            "-keyout", &format!("{ca}.key"), "-out", &format!("{ca}.crt"),
            "-addext", "basicConstraints=critical,CA:TRUE",
            "-addext", "keyUsage=critical,keyCertSign,cRLSign",
        ],
    );
}

/// A certificate `name` (`name.key`, `name.crt`) signed by CA `ca`, with extensions `ext`.
#[rustfmt::skip]
fn cert(dir: &Path, ca: &str, name: &str, ext: &str) {
    std::fs::write(dir.join(format!("{name}.ext")), ext).unwrap();
    openssl(
        dir,
        &[
            "req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
            "-subj", &format!("/CN={name}"), "-keyout", &format!("{name}.key"),
            "-out", &format!("{name}.csr"),
        ],
    );
    openssl(
        dir,
        &[
            "x509", "-req", "-in", &format!("{name}.csr"), "-CA", &format!("{ca}.crt"),
            "-CAkey", &format!("{ca}.key"), "-CAcreateserial", "-days", "2",
            "-out", &format!("{name}.crt"), "-extfile", &format!("{name}.ext"),
        ],
    );
}

/// A Zenoh config file `name.json5` in `dir` with these TLS settings.
fn zenoh_file(dir: &Path, name: &str, tls: &[(&str, &str)]) -> String {
    let items: Vec<String> = tls
        .iter()
        .map(|(k, v)| match *v {
            "true" | "false" => format!("{k}: {v}"),
            v => format!("{k}: {:?}", dir.join(v).display().to_string()),
        })
        .collect();
    let path = dir.join(format!("{name}.json5"));
    std::fs::write(
        &path,
        format!(
            "{{ transport: {{ link: {{ tls: {{ {} }} }} }} }}\n",
            items.join(", ")
        ),
    )
    .unwrap();
    path.display().to_string()
}

#[test]
fn only_hosts_with_a_certificate_of_the_missions_ca_join() {
    if skip("hosts-tls") {
        return;
    }
    if Command::new("openssl").arg("version").output().is_err() {
        support::unmet(
            "hosts-tls",
            "no `openssl` on PATH to make the test certificates",
            "install openssl (scripts/setup does)",
        );
        return;
    }
    let hosts = Hosts::new().expect("two network namespaces");
    let m = Mission::new("hosts-tls");
    let d = m.dir.path().join("pki");
    std::fs::create_dir_all(&d).unwrap();
    ca(&d, "ca");
    ca(&d, "rogue-ca");
    let server = format!(
        "subjectAltName=IP:{}\nextendedKeyUsage=serverAuth\n",
        hosts.addrs[0]
    );
    cert(&d, "ca", "world", &server);
    cert(&d, "ca", "host-b", "extendedKeyUsage=clientAuth\n");
    cert(&d, "rogue-ca", "rogue", "extendedKeyUsage=clientAuth\n");
    let home = zenoh_file(
        &d,
        "home",
        &[
            ("root_ca_certificate", "ca.crt"),
            ("listen_private_key", "world.key"),
            ("listen_certificate", "world.crt"),
            ("enable_mtls", "true"),
        ],
    );
    let client = |name: &str, key: Option<(&str, &str)>| {
        let mut tls = vec![("root_ca_certificate", "ca.crt"), ("enable_mtls", "true")];
        if let Some((k, c)) = key {
            tls.extend([("connect_private_key", k), ("connect_certificate", c)]);
        }
        zenoh_file(&d, name, &tls)
    };
    let good = client("good", Some(("host-b.key", "host-b.crt")));
    let rogue = client("rogue", Some(("rogue.key", "rogue.crt")));
    let none = client("none", None);

    let (config, seed) = ("config/paper.toml", 8u64);
    let (json, dig, log) = (m.path("tls.json"), m.path("tls.dig"), m.path("tls.log"));
    let endpoint = hosts.endpoint("tls");
    let mut a = bounded(
        &format!(
            "world --mission {} --config {config} --seed {seed} --listen {endpoint} --remote gatherer:1 \
             --zenoh-config {home} --json {} --digests {}",
            m.name,
            json.display(),
            dig.display()
        ),
        &log,
    );
    a.push_str(" &\nw=$!\n");
    for (r, i) in [
        ("hunter", 0),
        ("hunter", 1),
        ("hunter", 2),
        ("hunter", 3),
        ("gatherer", 0),
    ] {
        a.push_str(&bounded(
            &format!("{r} --mission {} --id {i}", m.name),
            &log,
        ));
        a.push_str(" &\n");
    }
    a.push_str("wait $w; s=$?; wait; exit $s\n");
    let world = hosts.spawn(0, &m, "rt-a", &a);
    // Without a certificate, and with one of another CA: refused, with a clear error.
    for (what, file) in [("no certificate", &none), ("another CA's", &rogue)] {
        let start = Instant::now();
        let b = format!(
            "\"$HGMP\" gatherer --mission {} --id 1 --connect {endpoint} --zenoh-config {file} \
             --join-timeout-ms 3000",
            m.name
        );
        let o = wait_with_watchdog(hosts.spawn(1, &m, "rt-rogue", &b), MINUTE);
        let err = String::from_utf8_lossy(&o.stderr);
        eprintln!(
            "{what}: refused in {:.2} s: {err}",
            start.elapsed().as_secs_f64()
        );
        assert_eq!(o.status.code(), Some(2), "{what}: {}", output(&o));
        assert!(
            err.contains("zenoh"),
            "{what}: the error names zenoh: {err}"
        );
    }
    let b = bounded(
        &format!(
            "gatherer --mission {} --id 1 --connect {endpoint} --zenoh-config {good}",
            m.name
        ),
        &log,
    );
    let away = hosts.spawn(1, &m, "rt-b", &b);
    assert_ok(world, 2 * MINUTE, "world's host", &log);
    assert_ok(away, MINUTE, "remote host", &log);
    let mut c = m.hgmp();
    let (ij, id) = (m.path("in.json"), m.path("in.dig"));
    c.args(["run", "-q", "--transport", "inproc", "--config", config])
        .args(["--seed", &seed.to_string(), "--json"])
        .arg(&ij)
        .arg("--digests")
        .arg(&id);
    let o = watchdog(c, MINUTE);
    assert!(o.status.success(), "inproc: {}", output(&o));
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    assert!(read(&dig) == read(&id), "digests differ over TLS");
    assert!(read(&json) == read(&ij), "reports differ over TLS");
    assert!(hosts.wait_empty(Duration::from_secs(10)));
    drop(hosts);
    m.assert_clean();
    assert_rt_clean(&m, &["rt-a", "rt-b", "rt-rogue"]);
}
