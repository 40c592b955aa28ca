//! Is the world's host still there? When the world's liveliness token goes, Zenoh does not say
//! why: the world ended (its process died with its host's bridge) or the link is down (a
//! partition: the lease ran out). A bridge on another host tells the two apart by knocking on
//! the world's endpoints itself: a host that *refuses* the connection is up with nothing
//! listening (the world is gone: leave now); a host that does not answer, or a network that is
//! unreachable, may come back (wait, up to `--rejoin-for`). Not for endpoints found by
//! scouting (none to knock on: the bridge then waits the whole `--rejoin-for`).

use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

/// What knocking on the world's endpoints found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Reach {
    /// Something listens on one of them (the world, or its host coming back).
    Open,
    /// Every one of them refused: the hosts are up, no world listens.
    Refused,
    /// No answer, no route, or nothing to knock on: maybe a partition.
    Unknown,
}

/// How long one knock waits for an answer.
const KNOCK: Duration = Duration::from_millis(300);

/// How often a bridge cut off from the world's host knocks.
const EVERY: Duration = Duration::from_millis(250);

/// Why this host's agents must leave a world they lost.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Leave {
    /// `--rejoin-for` is zero.
    AtOnce,
    /// The world's host refuses the connection: no world listens there any more.
    Refused,
    /// The world's host did not come back within `--rejoin-for`.
    TooLong,
}

/// A bridge's wait for the world's host after its token went (a level: cut off or not).
pub(crate) struct Rejoin {
    within: Duration,
    endpoints: Vec<String>,
    /// Since when the world's host is out of reach, and the next knock.
    cut: Option<(Instant, Instant)>,
}

impl Rejoin {
    pub(crate) fn new(within: Duration, endpoints: Vec<String>) -> Rejoin {
        Rejoin {
            within,
            endpoints,
            cut: None,
        }
    }

    pub(crate) fn within(&self) -> Duration {
        self.within
    }

    /// The world's token went. `Some`: leave now.
    pub(crate) fn cut(&mut self, now: Instant) -> Option<Leave> {
        if self.within.is_zero() {
            return Some(Leave::AtOnce);
        }
        self.cut.get_or_insert((now, now));
        None
    }

    /// The world's token came (again): how long it was out of reach, if it was.
    pub(crate) fn back(&mut self, now: Instant) -> Option<Duration> {
        self.cut.take().map(|(since, _)| now - since)
    }

    /// While cut off: whether to leave now (knocks at most every [`EVERY`]).
    pub(crate) fn poll(&mut self, now: Instant) -> Option<Leave> {
        let (since, next) = self.cut.as_mut()?;
        if now - *since > self.within {
            return Some(Leave::TooLong);
        }
        if now < *next {
            return None;
        }
        *next = now + EVERY;
        (knock(&self.endpoints) == Reach::Refused).then_some(Leave::Refused)
    }
}

/// The `host:port` of a TCP-based Zenoh endpoint (`tcp/10.0.0.1:7447`, `tls/host:7447?x#y`).
fn address(endpoint: &str) -> Option<&str> {
    let (proto, rest) = endpoint.split_once('/')?;
    if !matches!(proto, "tcp" | "tls") {
        return None;
    }
    let end = rest.find(['?', '#']).unwrap_or(rest.len());
    let addr = &rest[..end];
    (!addr.is_empty()).then_some(addr)
}

/// The endpoints a client of `config` connects to (a list, or a list per mode).
pub(crate) fn endpoints(config: &zenoh::Config) -> Vec<String> {
    let Ok(json) = config.get_json("connect/endpoints") else {
        return Vec::new();
    };
    let list = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|e| e.as_str().map(str::to_owned))
                    .collect()
            })
            .unwrap_or_default()
    };
    match serde_json::from_str::<serde_json::Value>(&json) {
        Ok(v) if v.is_array() => list(&v),
        Ok(v) => v.get("client").map(list).unwrap_or_default(),
        Err(_) => Vec::new(),
    }
}

/// Knock on every endpoint (each at most [`KNOCK`] per address).
pub(crate) fn knock(endpoints: &[String]) -> Reach {
    let mut refused = 0;
    let mut tried = 0;
    for e in endpoints {
        let Some(addrs) = address(e).and_then(|a| a.to_socket_addrs().ok()) else {
            continue;
        };
        for a in addrs {
            tried += 1;
            match TcpStream::connect_timeout(&a, KNOCK) {
                Ok(_) => return Reach::Open,
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => refused += 1,
                Err(_) => {}
            }
        }
    }
    if tried > 0 && refused == tried {
        Reach::Refused
    } else {
        Reach::Unknown
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_of_tcp_and_tls_endpoints_only() {
        assert_eq!(address("tcp/10.0.0.1:7447"), Some("10.0.0.1:7447"));
        assert_eq!(address("tls/h:7447?x=1#iface=v"), Some("h:7447"));
        assert_eq!(address("tcp/[::1]:7447"), Some("[::1]:7447"));
        assert_eq!(address("udp/10.0.0.1:7447"), None);
        assert_eq!(address("tcp/"), None);
        assert_eq!(address("garbage"), None);
    }

    #[test]
    fn a_listener_is_open_a_closed_port_refuses_nothing_is_unknown() {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let open = format!("tcp/{}", l.local_addr().unwrap());
        assert_eq!(knock(std::slice::from_ref(&open)), Reach::Open);
        drop(l);
        // The port was just freed: nothing listens on it now.
        assert_eq!(knock(&[open]), Reach::Refused);
        assert_eq!(knock(&[]), Reach::Unknown);
        assert_eq!(knock(&["udp/127.0.0.1:1".into()]), Reach::Unknown);
    }

    #[test]
    fn a_cut_off_bridge_leaves_when_refused_or_after_the_bound_and_not_when_back() {
        let t0 = Instant::now();
        assert_eq!(
            Rejoin::new(Duration::ZERO, vec![]).cut(t0),
            Some(Leave::AtOnce)
        );
        // Nothing to knock on: only the bound ends the wait.
        let mut r = Rejoin::new(Duration::from_secs(5), vec![]);
        assert_eq!(r.poll(t0), None, "not cut off");
        assert_eq!(r.cut(t0), None);
        assert_eq!(r.poll(t0 + Duration::from_secs(4)), None);
        assert_eq!(
            r.back(t0 + Duration::from_secs(4)),
            Some(Duration::from_secs(4))
        );
        assert_eq!(r.poll(t0 + Duration::from_secs(9)), None, "back: no wait");
        assert_eq!(r.cut(t0 + Duration::from_secs(10)), None);
        assert_eq!(r.poll(t0 + Duration::from_secs(16)), Some(Leave::TooLong));
        // A host that refuses: leave at the first knock.
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let e = format!("tcp/{}", l.local_addr().unwrap());
        let mut r = Rejoin::new(Duration::from_secs(60), vec![e]);
        assert_eq!(r.cut(t0), None);
        assert_eq!(r.poll(t0), None, "something listens");
        drop(l);
        assert_eq!(
            r.poll(t0 + Duration::from_millis(100)),
            None,
            "not yet the next knock"
        );
        assert_eq!(r.poll(t0 + EVERY), Some(Leave::Refused));
    }

    #[test]
    fn endpoints_come_from_a_list_or_the_clients_list() {
        let mut c = zenoh::Config::default();
        c.insert_json5("connect/endpoints", r#"["tcp/1.2.3.4:7447"]"#)
            .unwrap();
        assert_eq!(endpoints(&c), vec!["tcp/1.2.3.4:7447".to_string()]);
        c.insert_json5(
            "connect/endpoints",
            r#"{ client: ["tls/h:1"], peer: ["tcp/x:2"] }"#,
        )
        .unwrap();
        assert_eq!(endpoints(&c), vec!["tls/h:1".to_string()]);
    }
}
