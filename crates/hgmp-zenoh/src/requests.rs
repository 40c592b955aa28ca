//! A hunter's requests to a gatherer on another host: the hunter's host's bridge takes the
//! iceoryx2 request at the gatherer's proxy and sends it as a Zenoh query to the gatherer's
//! queryable; the gatherer's host hands the query to the gatherer over iceoryx2
//! request/response (through the hunter's proxy's client) and replies with its response.

use crate::BridgeError;
use crate::codec::Wire;
use crate::proxy::{BUDGET, Core, Inbound};
use hgmp_ipc::services::S;
use hgmp_model::messages::AgentId;
use hgmp_proto::gatherer_to_hunter::{self, ResponseWire};
use hgmp_proto::hunter_to_gatherer::{self, RequestWire};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::prelude::*;
use std::time::Instant;
use tracing::{debug, warn};
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::{ConsolidationMode, Query};

pub(crate) type Active = ActiveRequest<S, RequestWire, (), ResponseWire, ()>;
pub(crate) type Pending = PendingResponse<S, RequestWire, (), ResponseWire, ()>;

/// A local hunter's request to a gatherer elsewhere, waiting for the Zenoh reply.
pub(crate) struct Outgoing {
    active: Active,
    gatherer: usize,
    hunter: u32,
    since: Instant,
}

/// A hunter's request from elsewhere, handed to a local gatherer, waiting for its response.
pub(crate) struct Incoming {
    query: Query,
    pending: Pending,
    since: Instant,
}

impl Core {
    /// A request of this mission whose sender is the hunter it speaks for.
    fn request_fits(&self, w: &RequestWire) -> bool {
        hgmp_ipc::wire::fits(
            &w.header,
            self.mission(),
            hunter_to_gatherer::kind::REQUEST,
            None,
        ) && self.slot(AgentId::hunter(w.hunter)) == Some(w.header.sender as usize)
    }

    /// Requests of this host's hunters to gatherers elsewhere: sent as Zenoh queries.
    pub fn serve_proxies(&mut self) -> Result<(), BridgeError> {
        for g in 0..self.proxies.len() {
            let mut taken = 0;
            while taken < BUDGET {
                let Some(server) = self.proxies[g].as_ref().and_then(|p| p.server.as_ref()) else {
                    break;
                };
                let Some(active) = server
                    .receive()
                    .map_err(|e| hgmp_ipc::IpcError::iox("a proxy receiving a request", e))?
                else {
                    break;
                };
                taken += 1;
                let w = *active.payload();
                let node = active.header().node_id().value();
                let sender = w.header.sender as usize;
                let ok = self.request_fits(&w)
                    && self.is_here(sender)
                    && node != 0
                    && self.nodes.get(sender) == Some(&node);
                if !ok {
                    self.refused += 1;
                    continue;
                }
                let id = self.next_request;
                self.next_request += 1;
                let (tx, poke) = (self.tx.clone(), self.poke.clone());
                let key = self.keys.request(self.agents[g].index, sender);
                let sent = self
                    .session
                    .get(key)
                    .payload(w.to_bytes())
                    .consolidation(ConsolidationMode::None)
                    .congestion_control(CongestionControl::Block)
                    .express(true)
                    .timeout(self.deadline)
                    .callback(move |reply| {
                        let bytes = reply.result().ok().map(|s| s.payload().to_bytes().to_vec());
                        let _ = tx.send(Inbound::Reply(id, bytes));
                        poke.poke();
                    })
                    .wait();
                if let Err(e) = sent {
                    // The hunter's own deadline ends the request.
                    warn!("cannot send a request over zenoh: {e}");
                    continue;
                }
                self.outgoing.insert(
                    id,
                    Outgoing {
                        active,
                        gatherer: g,
                        hunter: w.hunter,
                        since: Instant::now(),
                    },
                );
            }
        }
        Ok(())
    }

    /// The answer to outgoing request `id` (a query's end without one is `None`).
    pub fn on_reply(&mut self, id: u64, bytes: Option<Vec<u8>>) {
        let Some(bytes) = bytes else {
            // The query ended. A reply came first (and took the request) or none will.
            return;
        };
        let Some(o) = self.outgoing.remove(&id) else {
            return;
        };
        let w = match ResponseWire::from_bytes(&bytes) {
            Ok(w) => w,
            Err(e) => {
                warn!("refused a response from the network: {e}");
                self.refused += 1;
                return;
            }
        };
        let kind = gatherer_to_hunter::kind::RESPONSE;
        if !hgmp_ipc::wire::fits(&w.header, self.mission(), kind, None)
            || w.header.sender as usize != o.gatherer
            || w.hunter != o.hunter
        {
            self.refused += 1;
            return;
        }
        if let Err(e) = o.active.send_copy(w) {
            debug!("the hunter went away before its response: {e:?}");
        }
        let env = &self.env;
        if let Some(p) = self.proxies[o.gatherer].as_mut() {
            p.ring(env, o.hunter);
        }
    }

    /// A request from a hunter elsewhere for a gatherer here: handed to the gatherer through
    /// the hunter's proxy.
    pub fn on_query(&mut self, query: Query) {
        // The key names the gatherer and the hunter's slot; the request must say the same.
        let of = self.keys.request_of(query.key_expr().as_str());
        let w = query
            .payload()
            .map(|p| p.to_bytes())
            .ok_or(crate::codec::CodecError::Empty)
            .and_then(|b| RequestWire::from_bytes(&b));
        let (Some((j, from)), Ok(w)) = (of, w) else {
            self.refused += 1;
            return;
        };
        if from != w.header.sender as usize {
            warn!(
                slot = from,
                sender = w.header.sender,
                "refused a request that speaks for another hunter"
            );
            self.refused += 1;
            return;
        }
        let gs = self.slot(AgentId::gatherer(j));
        let sender = w.header.sender as usize;
        let ok =
            self.request_fits(&w) && gs.is_some_and(|g| self.is_here(g)) && !self.is_here(sender);
        let (Some(gs), true) = (gs, ok) else {
            self.refused += 1;
            return;
        };
        let env = &self.env;
        let Some(proxy) = self.proxies.get_mut(sender).and_then(|p| p.as_mut()) else {
            self.refused += 1;
            return;
        };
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
    pub fn poll_incoming(&mut self) {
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
