//! A hunter's requests to a gatherer on another host: the hunter's host's bridge takes the
//! iceoryx2 request at the gatherer's proxy and sends it as a Zenoh query to the gatherer's
//! queryable; the gatherer's host hands the query to the gatherer over iceoryx2
//! request/response (through the hunter's proxy's client) and replies with its response.

use crate::BridgeError;
use crate::codec::{CodecError, Wire};
use crate::gate::Gate;
use crate::net::{BUDGET, Inbound, Net};
use crate::proxy::Proxy;
use hgmp_proto::gatherer_to_hunter::ResponseWire;
use hgmp_proto::hunter_to_gatherer::RequestWire;
use hgmp_shm::{MissionEnv, S, ShmError};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::prelude::PayloadHeader;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tracing::{debug, warn};
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::{ConsolidationMode, Query};

type Active = ActiveRequest<S, RequestWire, (), ResponseWire, ()>;
type Pending = PendingResponse<S, RequestWire, (), ResponseWire, ()>;

/// A local hunter's request to a gatherer elsewhere, waiting for the Zenoh reply.
struct Outgoing {
    active: Active,
    gatherer: usize,
    hunter: u32,
    since: Instant,
}

/// A hunter's request from elsewhere, handed to a local gatherer, waiting for its response.
struct Incoming {
    query: Query,
    pending: Pending,
    since: Instant,
}

/// The requests a bridge carries, both ways.
pub(crate) struct Requests {
    /// How long a request may wait for its answer (the mission's phase deadline).
    deadline: Duration,
    outgoing: BTreeMap<u64, Outgoing>,
    next: u64,
    incoming: Vec<Incoming>,
}

impl Requests {
    pub(crate) fn new(deadline: Duration) -> Requests {
        Requests {
            deadline,
            outgoing: BTreeMap::new(),
            next: 0,
            incoming: Vec::new(),
        }
    }

    /// Requests of this host's hunters to gatherers elsewhere (at their proxies' servers):
    /// sent as Zenoh queries.
    pub(crate) fn send_out(
        &mut self,
        proxies: &[Option<Proxy>],
        gate: &mut Gate,
        net: &Net,
    ) -> Result<(), BridgeError> {
        for (g, p) in proxies.iter().enumerate() {
            let Some((server, j)) = p
                .as_ref()
                .and_then(|p| Some((p.server.as_ref()?, p.agent.index)))
            else {
                continue;
            };
            for _ in 0..BUDGET {
                let Some(active) = server
                    .receive()
                    .map_err(|e| ShmError::iox("a proxy receiving a request", e))?
                else {
                    break;
                };
                let w = *active.payload();
                if !gate.request_from_here(&w, active.header().node_id().value()) {
                    continue;
                }
                let id = self.next;
                self.next += 1;
                if self.query(net, j, &w, id) {
                    let o = Outgoing {
                        active,
                        gatherer: g,
                        hunter: w.hunter,
                        since: Instant::now(),
                    };
                    self.outgoing.insert(id, o);
                }
            }
        }
        Ok(())
    }

    /// Send `w` as query `id` to gatherer `j`'s queryable; false if it could not go (the
    /// hunter's own deadline then ends the request).
    fn query(&self, net: &Net, j: u32, w: &RequestWire, id: u64) -> bool {
        let hand = net.hand.clone();
        let sent = net
            .session
            .get(net.keys.request(j, w.header.sender as usize))
            .payload(w.to_bytes())
            .consolidation(ConsolidationMode::None)
            .congestion_control(CongestionControl::Block)
            .express(true)
            .timeout(self.deadline)
            .callback(move |reply| {
                let bytes = reply.result().ok().map(|s| s.payload().to_bytes().to_vec());
                hand.give(Inbound::Reply(id, bytes));
            })
            .wait();
        if let Err(e) = &sent {
            warn!("cannot send a request over zenoh: {e}");
        }
        sent.is_ok()
    }

    /// The answer to outgoing request `id` (a query's end without one is `None`).
    pub(crate) fn on_reply(
        &mut self,
        id: u64,
        bytes: Option<Vec<u8>>,
        gate: &mut Gate,
        proxies: &mut [Option<Proxy>],
        env: &MissionEnv,
    ) {
        // The query ended without a reply: one came first (and took the request), or none will.
        let Some(bytes) = bytes else { return };
        let Some(o) = self.outgoing.remove(&id) else {
            return;
        };
        let w = match ResponseWire::from_bytes(&bytes) {
            Ok(w) => w,
            Err(e) => {
                warn!("refused a response from the network: {e}");
                gate.refuse();
                return;
            }
        };
        if !gate.response_fits(&w, o.gatherer, o.hunter) {
            return;
        }
        if let Err(e) = o.active.send_copy(w) {
            debug!("the hunter went away before its response: {e:?}");
        }
        if let Some(p) = proxies[o.gatherer].as_mut() {
            p.ring(env, o.hunter);
        }
    }

    /// A request from a hunter elsewhere on the key of gatherer and hunter `to`, for a gatherer
    /// here: handed to the gatherer through the hunter's proxy.
    pub(crate) fn on_query(
        &mut self,
        to: Option<(u32, usize)>,
        query: Query,
        gate: &mut Gate,
        proxies: &mut [Option<Proxy>],
        env: &MissionEnv,
    ) {
        // The key names the gatherer and the hunter's slot; the request must say the same.
        let w = query
            .payload()
            .map(|p| p.to_bytes())
            .ok_or(CodecError::Empty)
            .and_then(|b| RequestWire::from_bytes(&b));
        let (Some(to), Ok(w)) = (to, w) else {
            gate.refuse();
            return;
        };
        let Some((gs, sender)) = gate.request_from_away(to, &w) else {
            return;
        };
        let Some(proxy) = proxies.get_mut(sender).and_then(|p| p.as_mut()) else {
            gate.refuse();
            return;
        };
        let j = to.0;
        let pending = match proxy.client(env, j, gs as u32) {
            Ok((client, bell)) => {
                let p = client.send_copy(w);
                bell.ring();
                p
            }
            Err(e) => {
                warn!(gatherer = j, "cannot reach the gatherer: {e}");
                return;
            }
        };
        match pending {
            Ok(pending) => self.incoming.push(Incoming {
                query,
                pending,
                since: Instant::now(),
            }),
            Err(e) => warn!(gatherer = j, "cannot send a request: {e:?}"),
        }
    }

    /// Reply to the requests whose gatherers answered; forget those too old to matter.
    pub(crate) fn poll(&mut self) {
        let deadline = self.deadline;
        self.incoming.retain(|inc| match inc.pending.receive() {
            Ok(Some(r)) => {
                let bytes = r.payload().to_bytes();
                let sent = inc
                    .query
                    .reply(inc.query.key_expr().clone(), bytes)
                    .express(true)
                    .wait();
                if let Err(e) = sent {
                    debug!("cannot reply to a request: {e}");
                }
                false
            }
            Ok(None) => inc.since.elapsed() < deadline * 2,
            Err(_) => false,
        });
        self.outgoing
            .retain(|_, o| o.since.elapsed() < deadline * 2);
    }
}
