//! Case b, raw iceoryx2 request/response ping-pong of a `u64`, with the same waiting strategy
//! (an event service per side, `Listener::timed_wait`): what HGMP's exchange costs on top. Case
//! d is the same with semaphore events (`sem.rs`): generic over the service type, the
//! services named under `KIND/` (`raw/` or `sem/`).

use crate::Side;
use crate::common::{Mode, R, err, wait_for};
use crate::kids::{Kid, Pinger, Served, serve_loop};
use hgmp_shm::MissionEnv;
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use std::time::Duration;

/// Raw iceoryx2: answer `v` with `v + 1`.
pub fn child<S: Service>(kind: &str, name: &str, mode: Mode, parent: u32) -> R<()> {
    let env = MissionEnv::new(name).map_err(err("mission"))?;
    let node = NodeBuilder::new()
        .config(&env.config)
        .create::<S>()
        .map_err(err("node"))?;
    let svc = |what: &str| env.service(&format!("{kind}/{what}")).map_err(err("name"));
    let rr = node
        .service_builder(&svc("rr")?)
        .request_response::<u64, u64>()
        .open()
        .map_err(err("rr"))?;
    let server: Server<S, u64, (), u64, ()> =
        rr.server_builder().create().map_err(err("server"))?;
    let ev_g = node
        .service_builder(&svc("ev/g")?)
        .event()
        .open()
        .map_err(err("ev/g"))?;
    let ev_h = node
        .service_builder(&svc("ev/h")?)
        .event()
        .open()
        .map_err(err("ev/h"))?;
    let listener = ev_g.listener_builder().create().map_err(err("listener"))?;
    let notifier = ev_h.notifier_builder().create().map_err(err("notifier"))?;
    serve_loop(
        mode,
        parent,
        &mut crate::kids::OnListener(&listener),
        || {
            let Some(active) = server.receive().map_err(err("receiving a request"))? else {
                return Ok(Served::Idle);
            };
            let v = *active.payload();
            if v == u64::MAX {
                return Ok(Served::Stop);
            }
            active.send_copy(v + 1).map_err(err("sending a response"))?;
            drop(active);
            let _ = notifier.notify();
            Ok(Served::Busy)
        },
    )
}

/// Raw iceoryx2 ping-pong.
pub struct Raw<S: Service> {
    mode: Mode,
    client: Client<S, u64, (), u64, ()>,
    gatherer: Notifier<S>,
    listener: Listener<S>,
    kid: Kid,
}

impl<S: Service> Pinger for Raw<S> {
    fn once(&mut self, i: u32) -> R<()> {
        let v = i as u64;
        let pending = self.client.send_copy(v).map_err(err("sending"))?;
        let _ = self.gatherer.notify();
        let got = wait_for(
            self.mode,
            "raw",
            || {
                Ok(pending
                    .receive()
                    .map_err(err("receiving"))?
                    .map(|r| *r.payload()))
            },
            || {
                let _ = self.listener.timed_wait(|_| {}, Duration::from_millis(100));
            },
        )?;
        if got != v + 1 {
            return Err(format!("raw: reply {got} to {v}"));
        }
        Ok(())
    }

    fn stop(&mut self) {
        let _ = self.client.send_copy(u64::MAX);
        let _ = self.gatherer.notify();
        self.kid.finish(Duration::from_secs(5));
    }
}

/// The parent's side of case b (`kind` "raw", `node` the side's node) or d ("sem").
pub fn pinger<S: Service>(side: &Side, node: &Node<S>, kind: &str, mode: Mode) -> R<Raw<S>> {
    let svc = |what: &str| {
        side.env
            .service(&format!("{kind}/{what}"))
            .map_err(err("name"))
    };
    let open_ev = |what: &str| {
        node.service_builder(&svc(what)?)
            .event()
            .open()
            .map_err(err(what))
    };
    let rr = node
        .service_builder(&svc("rr")?)
        .request_response::<u64, u64>()
        .open()
        .map_err(err("rr"))?;
    let client = rr.client_builder().create().map_err(err("client"))?;
    let gatherer = open_ev("ev/g")?
        .notifier_builder()
        .create()
        .map_err(err("notifier"))?;
    let listener = open_ev("ev/h")?
        .listener_builder()
        .create()
        .map_err(err("listener"))?;
    let kid = Kid::spawn(&[kind, mode.name(), &side.env.name])?;
    Ok(Raw {
        mode,
        client,
        gatherer,
        listener,
        kid,
    })
}
