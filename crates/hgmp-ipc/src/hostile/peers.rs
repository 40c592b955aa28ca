//! The fixture's attacks on a gatherer-side allocator's traffic (missions whose allocator claims:
//! greedy, CBBA, a user's): (e) messages on the gatherers' `peer` service in every gatherer's
//! name, plausible, stale and malformed, and (f) claims of announced tasks in every gatherer's
//! name on `up`. A few slices a tick: the service keeps 4 a connection, so more would only
//! overwrite each other in the fixture's own queues.

use super::Hostile;
use hgmp_model::limits::MAX_PEER_ENTRIES;
use hgmp_model::messages::AgentId;
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_gatherer::{self, PeerWire};
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::{NONE, PROTOCOL_VERSION};

/// How many kinds of peer slice [`Hostile::peer_slice`] makes.
const PEER_VARIANTS: u32 = 14;

/// One message of a slice: (task, agent, tick, value) entries, all of `from` to `to`.
fn message(h: Header, from: u32, to: u32, entries: &[(u32, u32, u32, f64)]) -> Vec<PeerWire> {
    entries
        .iter()
        .map(|&(task, agent, tick, value)| PeerWire {
            header: h,
            from,
            to,
            message: 0,
            entries: entries.len() as u32,
            task,
            agent,
            tick,
            _reserved: 0,
            value,
        })
        .collect()
}

impl Hostile {
    fn gatherer_slot(&self, g: u32) -> u32 {
        self.agents
            .iter()
            .position(|a| *a == AgentId::gatherer(g))
            .map_or(WORLD, |s| s as u32)
    }

    /// Slice `variant` in gatherer `g`'s name: what a bidder that wins everything would say,
    /// then the same stale, from elsewhere and malformed.
    fn peer_slice(&self, tick: u32, g: u32, variant: u32) -> Vec<PeerWire> {
        let h = Header::new(
            self.mission,
            tick,
            self.gatherer_slot(g),
            gatherer_to_gatherer::kind::PEER,
        );
        // Every announced task won by g with a score nobody beats, and g's stamp of now.
        let mut wins: Vec<(u32, u32, u32, f64)> = self
            .announced
            .iter()
            .map(|&(_, t)| (t, g, 0, 1e12))
            .collect();
        wins.push((u32::MAX, g, tick, 0.0));
        let other = (g + 1) % self.gatherers.max(1);
        let mut items = message(h, g, NONE, &wins);
        let retag =
            |items: &mut Vec<PeerWire>, f: &dyn Fn(&mut PeerWire)| items.iter_mut().for_each(f);
        match variant {
            0 => {}
            1 => items = message(h, g, other, &wins),
            2 => retag(&mut items, &|w| w.header.tick = tick.wrapping_add(1)),
            3 => retag(&mut items, &|w| w.header.tick = tick.wrapping_sub(1)),
            4 => retag(&mut items, &|w| w.header.mission ^= 0x5a5a),
            5 => retag(&mut items, &|w| {
                w.header.version = PROTOCOL_VERSION.wrapping_sub(1)
            }),
            6 => retag(&mut items, &|w| w.header.kind = kind::DONE),
            // A sender that is no gatherer, or another than the header's.
            7 => retag(&mut items, &|w| w.from = self.gatherers + 3),
            8 => retag(&mut items, &|w| w.from = other),
            // More entries than allowed, than sent, or a message that changes sender halfway.
            9 => retag(&mut items, &|w| w.entries = MAX_PEER_ENTRIES as u32 + 1),
            10 => retag(&mut items, &|w| w.entries += 2),
            11 => {
                items.extend(message(h, other, NONE, &wins));
            }
            // Numbers that are no numbers.
            12 => {
                let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
                items = message(h, g, NONE, &bad.map(|v| (0, g, tick, v)));
            }
            _ => items.clear(),
        }
        items
    }

    /// (e) Three slices a tick on `peer`, their kinds and names rotating through the mission.
    pub(super) fn peers(&mut self, tick: u32) {
        if self.peer_pub.is_none() || self.gatherers == 0 {
            return;
        }
        for i in 0..3 {
            let n = self.stats.peers as u32 + i;
            let slice = self.peer_slice(tick, n % self.gatherers, n % PEER_VARIANTS);
            let Some(p) = &self.peer_pub else { return };
            let sent = p
                .loan_slice_uninit(slice.len())
                .map(|s| s.write_from_fn(|k| slice[k]).send().is_ok());
            if sent == Ok(true) {
                self.stats.peers += 1;
            }
        }
        for g in 0..self.gatherers {
            self.agent_notifiers[(self.hunters + g) as usize].ring();
        }
    }

    /// (f) In every gatherer's name, a claim of each announced task (and of one that is not),
    /// at an even share, with the step it would ride in.
    pub(super) fn claims(&mut self, tick: u32) {
        if self.peer_pub.is_none() {
            return;
        }
        let mut wanted: Vec<(u32, u32)> = self.announced.iter().take(4).copied().collect();
        wanted.push((0, self.tasks + 2));
        for g in 0..self.gatherers {
            let slot = self.gatherer_slot(g);
            for &(hunter, task) in &wanted {
                let mut m = ToWorld::new(self.header(tick, slot, kind::STEP));
                m.role = hgmp_proto::convert::role_to_wire(hgmp_model::messages::Role::Gatherer);
                m.index = g;
                m.has_claim = 1;
                m.claim_hunter = hunter;
                m.claim_task = task;
                m.claim_share = 0.5;
                self.up(m, |s| &mut s.claims);
            }
        }
        self.world_notifier.ring();
    }
}
