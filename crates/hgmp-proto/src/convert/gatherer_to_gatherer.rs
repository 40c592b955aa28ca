//! Gatherers -> gatherers: the messages of a gatherer-side allocator, one wire item per entry.

use super::*;
use crate::gatherer_to_gatherer::PeerWire;
use hgmp_model::limits::{MAX_PEER_ENTRIES, MAX_PEER_MESSAGES};
use hgmp_model::messages::{PeerEntry, PeerMessage};

/// The messages a gatherer sent in a tick (each with its receiver), as one slice.
pub fn peers_to_wire(h: Header, messages: &[PeerMessage]) -> Vec<PeerWire> {
    let mut out = Vec::new();
    for (k, m) in messages.iter().enumerate() {
        let item = |e: &PeerEntry| PeerWire {
            header: h,
            from: m.from,
            to: m.to.unwrap_or(NONE),
            message: k as u32,
            entries: m.entries.len() as u32,
            task: e.task,
            agent: e.agent,
            tick: e.tick,
            _reserved: 0,
            value: e.value,
        };
        if m.entries.is_empty() {
            out.push(item(&PeerEntry::default()));
        }
        out.extend(m.entries.iter().map(item));
    }
    out
}

/// Decode one slice of [`peers_to_wire`]: every message must be whole, its entries finite
/// and within the limits, and all of one sender.
pub fn peers_from_wire(items: &[PeerWire]) -> Result<Vec<PeerMessage>, ProtoError> {
    let bad = |field: &'static str, value: u64| ProtoError::Field { field, value };
    let mut out: Vec<PeerMessage> = Vec::new();
    let mut rest = items;
    while let Some(first) = rest.first() {
        let n = first.entries as usize;
        if n > MAX_PEER_ENTRIES {
            return Err(bad("entries", n as u64));
        }
        if out.len() >= MAX_PEER_MESSAGES * hgmp_model::limits::MAX_GATHERERS {
            return Err(bad("message", first.message as u64));
        }
        let take = n.max(1);
        if rest.len() < take {
            return Err(bad("entries", n as u64));
        }
        let (msg, tail) = rest.split_at(take);
        rest = tail;
        let same = |w: &PeerWire| {
            w.from == first.from
                && w.to == first.to
                && w.message == first.message
                && w.entries == first.entries
        };
        if !msg.iter().all(same) || items[0].from != first.from {
            return Err(bad("message", first.message as u64));
        }
        let mut entries = Vec::with_capacity(n);
        for w in &msg[..n] {
            entries.push(PeerEntry {
                task: w.task,
                agent: w.agent,
                tick: w.tick,
                value: finite("value", w.value)?,
            });
        }
        out.push(PeerMessage {
            from: first.from,
            to: unopt(first.to),
            entries,
        });
    }
    Ok(out)
}
