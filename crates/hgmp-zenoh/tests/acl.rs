//! The recipe of docs/multi-host.md ("Security"): mutual TLS, and Zenoh's access control on
//! the world's host pinning each host's certificate (its common name) to its own agents' keys
//! (`hgmp/<m>/up/<slot>`, one per slot). A host with a valid certificate that puts on another
//! slot's key is dropped by the world's host's Zenoh before the bridge sees it; the bridge
//! itself refuses a frame whose key is not its sender's slot. In one process, over TLS on the
//! loopback; the certificates are made with the `openssl` command (without it the tests are
//! skipped, or fail under `HGMP_REQUIRE_ALL`).

use std::path::Path;
use std::process::Command;
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// How long a wait for the other session may last: far beyond what a loaded machine needs.
const WATCHDOG: Duration = Duration::from_secs(60);

fn openssl(dir: &Path, args: &str) -> bool {
    Command::new("openssl")
        .args(args.split(' '))
        .current_dir(dir)
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A CA and certificates for `world` (127.0.0.1) and the host `host-b`, in `dir`.
fn pki(dir: &Path) -> bool {
    let ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    std::fs::write(
        dir.join("w.ext"),
        "subjectAltName=IP:127.0.0.1\nextendedKeyUsage=serverAuth\n",
    )
    .unwrap();
    std::fs::write(dir.join("b.ext"), "extendedKeyUsage=clientAuth\n").unwrap();
    openssl(
        dir,
        &format!(
            "req -x509 {ec} -days 2 -subj /CN=ca -keyout ca.key -out ca.crt \
             -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign"
        ),
    ) && [("world", "w.ext"), ("host-b", "b.ext")]
        .iter()
        .all(|(n, ext)| {
            openssl(
                dir,
                &format!("req {ec} -subj /CN={n} -keyout {n}.key -out {n}.csr"),
            ) && openssl(
                dir,
                &format!(
                    "x509 -req -in {n}.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 2 \
                     -out {n}.crt -extfile {ext}"
                ),
            )
        })
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The certificates, or None without `openssl`: the test then says it is skipped, or fails
/// under `HGMP_REQUIRE_ALL=1` (as `.ci/run` sets), where every test must run.
fn certificates(test: &str) -> Option<tempfile::TempDir> {
    if Command::new("openssl").arg("version").output().is_err() {
        let why = "no `openssl` on PATH to make the test certificates; install openssl \
                   (scripts/setup does)";
        let required = std::env::var("HGMP_REQUIRE_ALL").is_ok_and(|v| !v.is_empty() && v != "0");
        assert!(
            !required,
            "{test} cannot run: {why} (HGMP_REQUIRE_ALL is set)"
        );
        eprintln!("SKIPPED {test}: {why}");
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    assert!(pki(dir.path()), "openssl made the certificates");
    Some(dir)
}

fn quoted(d: &Path, n: &str) -> String {
    format!("{:?}", d.join(n).display().to_string())
}

/// The world's host's session on `endpoint` with mutual TLS, and access control denying
/// host-b `messages` on `keys` (a JSON list).
fn world_host(d: &Path, endpoint: &str, messages: &str, keys: &str) -> zenoh::Session {
    let mut home = zenoh::Config::default();
    let acl = format!(
        r#"{{
            enabled: true,
            default_permission: "allow",
            rules: [{{ id: "not-b", messages: {messages}, flows: ["ingress"], permission: "deny",
                      key_exprs: {keys} }}],
            subjects: [{{ id: "host-b", cert_common_names: ["host-b"] }}],
            policies: [{{ rules: ["not-b"], subjects: ["host-b"] }}],
        }}"#
    );
    for (k, v) in [
        ("mode", "\"peer\"".to_string()),
        ("scouting/multicast/enabled", "false".into()),
        ("listen/endpoints", format!("[\"{endpoint}\"]")),
        (
            "transport/link/tls/root_ca_certificate",
            quoted(d, "ca.crt"),
        ),
        (
            "transport/link/tls/listen_private_key",
            quoted(d, "world.key"),
        ),
        (
            "transport/link/tls/listen_certificate",
            quoted(d, "world.crt"),
        ),
        ("transport/link/tls/enable_mtls", "true".into()),
        ("access_control", acl),
    ] {
        home.insert_json5(k, &v)
            .unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    zenoh::open(home)
        .wait()
        .expect("the world's host's session")
}

/// host-b's client session, with its certificate.
fn host_b(d: &Path, endpoint: &str) -> zenoh::Session {
    let mut b = zenoh::Config::default();
    for (k, v) in [
        ("mode", "\"client\"".to_string()),
        ("scouting/multicast/enabled", "false".into()),
        ("connect/endpoints", format!("[\"{endpoint}\"]")),
        (
            "transport/link/tls/root_ca_certificate",
            quoted(d, "ca.crt"),
        ),
        (
            "transport/link/tls/connect_private_key",
            quoted(d, "host-b.key"),
        ),
        (
            "transport/link/tls/connect_certificate",
            quoted(d, "host-b.crt"),
        ),
        ("transport/link/tls/enable_mtls", "true".into()),
    ] {
        b.insert_json5(k, &v).unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    zenoh::open(b)
        .wait()
        .expect("host-b joins with its certificate")
}

#[test]
fn a_host_with_a_valid_certificate_cannot_put_on_another_slots_key() {
    let Some(dir) = certificates("acl-put") else {
        return;
    };
    let d = dir.path();
    let port = free_port();
    let endpoint = format!("tls/127.0.0.1:{port}");
    // The world's host: gatherer:1 (slot 5) is host-b's; hunter:3 (slot 3) is not.
    let home = world_host(
        d,
        &endpoint,
        r#"["put"]"#,
        r#"["hgmp/m1/up/0", "hgmp/m1/up/1", "hgmp/m1/up/2", "hgmp/m1/up/3", "hgmp/m1/up/4"]"#,
    );
    let (tx, rx) = mpsc::channel();
    let _sub = home
        .declare_subscriber("hgmp/m1/up/*")
        .callback(move |s| {
            let _ = tx.send((
                s.key_expr().as_str().to_owned(),
                s.payload().to_bytes().to_vec(),
            ));
        })
        .wait()
        .unwrap();
    let b = host_b(d, &endpoint);
    // Until the subscription reached host-b: its own slot's key, again and again.
    let end = Instant::now() + WATCHDOG;
    let mut got = Vec::new();
    while got.is_empty() {
        assert!(Instant::now() < end, "nothing came from host-b");
        b.put("hgmp/m1/up/5", "hello").wait().unwrap();
        got.extend(rx.recv_timeout(Duration::from_millis(100)));
    }
    // Another slot's key, then its own: the first is dropped, the second (after it on the
    // same link) comes.
    b.put("hgmp/m1/up/3", "forged").wait().unwrap();
    b.put("hgmp/m1/up/5", "last").wait().unwrap();
    let end = Instant::now() + WATCHDOG;
    loop {
        let left = end.saturating_duration_since(Instant::now());
        let (key, bytes) = rx.recv_timeout(left).expect("host-b's last put comes");
        assert_ne!(
            key, "hgmp/m1/up/3",
            "a put on another slot's key went through"
        );
        if bytes == b"last" {
            break;
        }
    }
    let _ = b.close().wait();
    let _ = home.close().wait();
}

#[test]
fn a_host_with_a_valid_certificate_cannot_query_for_another_hunter() {
    let Some(dir) = certificates("acl-query") else {
        return;
    };
    let d = dir.path();
    let endpoint = format!("tls/127.0.0.1:{}", free_port());
    // host-b runs hunter:3 (slot 3): its requests to gatherer 0 go on gatherer/0/3; those on
    // another hunter's slot (and the `down` stream of the world's host) are denied.
    let home = world_host(
        d,
        &endpoint,
        r#"["put", "query"]"#,
        r#"["hgmp/m1/down", "hgmp/m1/gatherer/*/0", "hgmp/m1/gatherer/*/1", "hgmp/m1/gatherer/*/2"]"#,
    );
    let (tx, rx) = mpsc::channel();
    let _q = home
        .declare_queryable("hgmp/m1/gatherer/0/*")
        .callback(move |q| {
            let key = q.key_expr().as_str().to_owned();
            let _ = q.reply(q.key_expr().clone(), "answer").wait();
            let _ = tx.send(key);
        })
        .wait()
        .unwrap();
    let b = host_b(d, &endpoint);
    let ask = |key: &str| -> usize {
        let replies = b
            .get(key)
            .timeout(Duration::from_millis(500))
            .wait()
            .unwrap();
        // Bounded: the query ends after its timeout.
        std::iter::from_fn(|| replies.recv().ok())
            .filter(|r| r.result().is_ok())
            .count()
    };
    // Until the queryable reached host-b: its own slot's key.
    let end = Instant::now() + WATCHDOG;
    while ask("hgmp/m1/gatherer/0/3") == 0 {
        assert!(Instant::now() < end, "host-b's own queries got no answer");
    }
    assert_eq!(
        ask("hgmp/m1/gatherer/0/1"),
        0,
        "a query for another hunter was answered"
    );
    assert_eq!(ask("hgmp/m1/gatherer/0/3"), 1, "its own still are");
    let seen: Vec<String> = rx.try_iter().collect();
    assert!(
        !seen.iter().any(|k| k == "hgmp/m1/gatherer/0/1"),
        "the world's host saw a denied query: {seen:?}"
    );
    let _ = b.close().wait();
    let _ = home.close().wait();
}
