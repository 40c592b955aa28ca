//! Raw Zenoh round trip of a hunter's request's size (the baseline of BENCHMARKS.md, "Agents on
//! two hosts"): a queryable that replies with a response's size, and a querier, over TCP.
//!
//! One process, loopback: `cargo run --release -p hgmp-zenoh --example ping`
//! Two hosts: `ping listen tcp/0.0.0.0:7448` on one, `ping connect tcp/HOST:7448 [N [PAUSE_US]]`
//! on the other (the querier prints the median and the 99th percentile). PAUSE_US: a pause
//! between round trips, so that both ends go idle between them as a mission's requests do (a
//! few per tick); without it they run back to back, every thread awake.

use hgmp_proto::gatherer_to_hunter::ResponseWire;
use hgmp_proto::hunter_to_gatherer::RequestWire;
use hgmp_zenoh::codec::Wire;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The bytes of a request and of its response on the wire (`hgmp_zenoh::codec`).
const REQUEST: usize = <RequestWire as Wire>::SIZE;
const RESPONSE: usize = <ResponseWire as Wire>::SIZE;

fn config(mode: &str, key: &str, endpoint: &str) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", &format!("{mode:?}")).unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c.insert_json5(key, &format!("[{endpoint:?}]")).unwrap();
    c
}

fn serve(endpoint: &str) -> zenoh::Session {
    let s = zenoh::open(config("peer", "listen/endpoints", endpoint))
        .wait()
        .expect("listening");
    let q = s
        .declare_queryable("ping/q")
        .callback(|q| {
            let _ = q.reply(q.key_expr().clone(), vec![7u8; RESPONSE]).wait();
        })
        .wait()
        .unwrap();
    std::mem::forget(q);
    s
}

fn query(endpoint: &str, n: usize, pause: Duration) {
    let s = zenoh::open(config("client", "connect/endpoints", endpoint))
        .wait()
        .expect("connecting");
    let mut times = Vec::with_capacity(n);
    for i in 0..n + 100 {
        let t = Instant::now();
        let replies = s
            .get("ping/q")
            .payload(vec![1u8; REQUEST])
            .timeout(Duration::from_secs(5))
            .wait()
            .unwrap();
        let got = replies.recv().is_ok();
        if i >= 100 && got {
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
        if !pause.is_zero() {
            std::thread::sleep(pause);
        }
    }
    times.sort_by(f64::total_cmp);
    let p = |q: f64| times[((times.len() as f64 - 1.0) * q) as usize];
    println!(
        "{} round trips of {REQUEST} + {RESPONSE} bytes: median {:.1} us, p99 {:.1} us",
        times.len(),
        p(0.5),
        p(0.99)
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("listen") => {
            let _s = serve(&args[1]);
            loop {
                std::thread::sleep(Duration::from_secs(3600));
            }
        }
        Some("connect") => query(
            &args[1],
            args.get(2).and_then(|n| n.parse().ok()).unwrap_or(2000),
            Duration::from_micros(args.get(3).and_then(|n| n.parse().ok()).unwrap_or(0)),
        ),
        _ => {
            let _s = serve("tcp/127.0.0.1:7448");
            query("tcp/127.0.0.1:7448", 2000, Duration::ZERO);
        }
    }
}
