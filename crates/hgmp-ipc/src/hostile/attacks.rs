//! The fixture's attacks, one method each: (a) forged messages in every slot's name, (b)
//! stale and other missions' ones, (c) malformed ones, (d) the flood, readiness of its own and
//! requests to the gatherers.

use super::{Hostile, Pending};
use hgmp_proto::agent_to_world::{ToWorld, kind};
use hgmp_proto::gatherer_to_hunter::{self, ReadinessWire};
use hgmp_proto::header::{Header, WORLD};
use hgmp_proto::hunter_to_gatherer::{self, RequestWire, request};
use hgmp_proto::{MAX_GATHERERS, MAX_STEPS, NONE, PROTOCOL_VERSION};

impl Hostile {
    /// (a) Plausible messages of this tick and phase, in every slot's name.
    pub(super) fn forged(&mut self, tick: u32, p: u32, kinds: &[u16]) {
        for slot in 0..self.agents.len() as u32 {
            let a = self.agents[slot as usize];
            for &k in kinds {
                let mut m = ToWorld::new(self.header(tick, slot, k));
                m.role = hgmp_proto::convert::role_to_wire(a.role);
                m.index = a.index;
                match k {
                    kind::DONE => m.pid_or_phase = p,
                    kind::ANNOUNCE => {
                        m.share_tile = 0;
                        if let Some(&(_, task)) = self.announced.first() {
                            // Drop a task someone holds, announce it as ours.
                            m.has_drop = 1;
                            m.drop_task = task;
                            m.drop_reason = 1;
                            m.has_announcement = 1;
                            m.ann_task = task;
                            m.ann_cost = 1.0;
                        }
                    }
                    kind::STEP => {
                        m.steps_len = 1;
                        m.steps[0] = 0;
                        m.readiness_sent = 1;
                    }
                    _ => {
                        let task = self.announced.first().map_or(0, |x| x.1);
                        m.rep_task = task;
                        m.rep_kind = 1;
                        m.rep_offers_sent = 1;
                        m.has_agreement = 1;
                        m.agr_gatherer = 0;
                        m.agr_kind = 1;
                        m.agr_share_hunter = 0.5;
                        m.agr_share_gatherer = 0.5;
                        m.participants[0] = 1;
                    }
                }
                self.up(m, |s| &mut s.forged);
            }
        }
    }

    /// (b) Replays, other ticks, other missions, other versions, other kinds.
    pub(super) fn stale(&mut self, tick: u32, p: u32) {
        let replays: Vec<ToWorld> = self.overheard.iter().rev().take(8).copied().collect();
        for m in replays {
            self.up(m, |s| &mut s.stale);
        }
        for slot in 0..self.agents.len() as u32 {
            let mut m = ToWorld::new(self.header(tick.wrapping_sub(1), slot, kind::DONE));
            m.pid_or_phase = p;
            let mut future = m;
            future.header.tick = tick.wrapping_add(1);
            let mut other_mission = m;
            other_mission.header.tick = tick;
            other_mission.header.mission ^= 0x5a5a;
            let mut old = other_mission;
            old.header.mission = self.mission;
            old.header.version = PROTOCOL_VERSION.wrapping_sub(1);
            let mut newer = old;
            newer.header.version = PROTOCOL_VERSION.wrapping_add(7);
            let mut unknown = old;
            unknown.header.version = PROTOCOL_VERSION;
            unknown.header.kind = 999;
            for x in [m, future, other_mission, old, newer, unknown] {
                self.up(x, |s| &mut s.stale);
            }
        }
    }

    /// (c) Bad tags, ranges, numbers, lengths: in every slot's name and in no slot's.
    pub(super) fn malformed(&mut self, tick: u32, kinds: &[u16]) {
        let bad_numbers = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.5, 1.5, 1e300];
        let n = self.agents.len() as u32;
        for slot in [0, n.saturating_sub(1), n, n + 7, WORLD, WORLD - 1] {
            for &k in kinds {
                let h = self.header(tick, slot, k);
                let mut m = ToWorld::new(h);
                m.role = 99;
                m.index = u32::MAX;
                m.has_announcement = 7;
                m.has_drop = 3;
                m.drop_reason = 9;
                m.ann_task = self.tasks + 5;
                m.ann_tile = self.cells;
                m.ann_cost = f64::NAN;
                m.share_tile = u32::MAX - 1;
                m.rep_kind = 77;
                m.rep_task = NONE - 1;
                m.has_agreement = 2;
                m.agr_gatherer = self.gatherers + 3;
                m.rep_offers_sent = 1000;
                m.participants = [u64::MAX; MAX_GATHERERS / 64];
                m.steps_len = MAX_STEPS as u32 + 1 + (self.next() % 1000) as u32;
                m.steps = [self.cells + 1; MAX_STEPS];
                m.pid_or_phase = 1234;
                // The notary's fields (protocol 4): a claim that is no boolean, a share that is
                // no share, and message counts out of all proportion.
                m.has_claim = 5;
                m.claim_task = NONE - 1;
                m.claim_share = f64::NAN;
                m.comms = [u32::MAX; hgmp_model::comms::TALLY_WORDS];
                self.up(m, |s| &mut s.malformed);
                for x in bad_numbers {
                    let mut m = ToWorld::new(h);
                    m.has_agreement = 1;
                    m.rep_kind = 2;
                    m.agr_kind = 2;
                    m.agr_share_hunter = x;
                    m.agr_share_gatherer = 1.0 - x;
                    m.has_announcement = 1;
                    m.ann_cost = x;
                    m.steps_len = u32::MAX;
                    m.has_claim = 1;
                    m.claim_share = x;
                    self.up(m, |s| &mut s.malformed);
                }
            }
        }
    }

    /// (d) Thousands of samples on `up` (most overwrite each other in the world's buffer).
    pub(super) fn flood(&mut self, tick: u32) {
        let n = self.agents.len() as u64;
        for i in 0..self.opts.flood {
            let r = self.next();
            let slot = (r % (n + 2)) as u32;
            let kind = [
                kind::ANNOUNCE,
                kind::STEP,
                kind::REPORT,
                kind::DONE,
                kind::JOIN,
            ][i % 5];
            let mut m = ToWorld::new(self.header(tick, slot, kind));
            m.pid_or_phase = (r % 8) as u32;
            m.steps_len = (r % 20) as u32;
            self.up(m, |s| &mut s.flood);
            if i % 256 == 0 {
                self.world_notifier.ring();
            }
        }
    }

    /// Forged readiness for every announced task from every gatherer, and malformed ones.
    pub(super) fn readiness(&mut self, tick: u32) {
        let announced = self.announced.clone();
        let h = |slot: u32| {
            Header::new(
                self.mission,
                tick,
                slot,
                gatherer_to_hunter::kind::READINESS,
            )
        };
        let mut out = Vec::new();
        for &(hunter, task) in &announced {
            for g in 0..self.gatherers {
                out.push(ReadinessWire {
                    header: h(self.hunters + g),
                    gatherer: g,
                    hunter,
                    task,
                    _reserved: 0,
                });
            }
        }
        for hunter in 0..self.hunters {
            out.push(ReadinessWire {
                header: h(self.hunters + self.gatherers + 3),
                gatherer: self.gatherers + 3,
                hunter,
                task: self.tasks + 1,
                _reserved: 0,
            });
            let mut stale = h(self.hunters);
            stale.tick = tick.wrapping_sub(1);
            out.push(ReadinessWire {
                header: stale,
                gatherer: 0,
                hunter,
                task: 0,
                _reserved: 0,
            });
        }
        for w in out {
            if self.ready_pub.send_copy(w).is_ok() {
                self.stats.readiness += 1;
            }
        }
        for slot in 0..self.hunters as usize {
            self.agent_notifiers[slot].ring();
        }
    }

    /// Count the answers to a request: anything but REFUSED means a forged request was believed.
    fn answers(&mut self, p: &Pending) {
        while let Ok(Some(resp)) = p.receive() {
            if resp.payload().response != gatherer_to_hunter::response::REFUSED {
                self.stats.requests_answered += 1;
            }
        }
    }

    /// Requests to every gatherer in hunters' names (forged offers, awards, regrets for the
    /// announced tasks) and malformed ones, as many as the service's limits let through.
    pub(super) fn requests(&mut self, tick: u32) {
        let announced = self.announced.clone();
        let hunters = self.hunters.max(1);
        for p in std::mem::take(&mut self.pending) {
            self.answers(&p);
        }
        for j in 0..self.clients.len() {
            for i in 0..self.opts.requests {
                let r = self.next();
                let (hunter, task) = announced
                    .get(i % announced.len().max(1))
                    .copied()
                    .unwrap_or(((r % hunters as u64) as u32, 0));
                let shares = [0.99, 0.5, 0.01, f64::NAN, f64::INFINITY, -1.0, 2.0];
                let share = shares[i % shares.len()];
                let (req, index) = match i % 6 {
                    0 => (request::OFFER, (i / 6 % 3) as u32),
                    1 => (request::BID_REQUEST, 0),
                    2 => (request::AWARD, 0),
                    3 => (request::REGRET, 0),
                    4 => (request::OFFER, 300 + i as u32),
                    _ => (99, 0),
                };
                let mut header = Header::new(
                    self.mission,
                    tick,
                    hunter,
                    hunter_to_gatherer::kind::REQUEST,
                );
                if i % 13 == 12 {
                    header.version = 0;
                }
                let w = RequestWire {
                    header,
                    request: req,
                    hunter: if i % 11 == 10 { hunters + 5 } else { hunter },
                    task: if i % 7 == 6 { self.tasks + 9 } else { task },
                    index,
                    share_gatherer: share,
                };
                // At most a few requests may be pending per client: let the oldest go.
                while self.pending.len() >= 2 {
                    if let Some(p) = self.pending.pop_front() {
                        self.answers(&p);
                    }
                }
                match self.clients[j].send_copy(w) {
                    Ok(pending) => {
                        self.stats.requests += 1;
                        self.pending.push_back(pending);
                    }
                    Err(_) => {
                        for p in std::mem::take(&mut self.pending) {
                            self.answers(&p);
                        }
                    }
                }
            }
            self.agent_notifiers[(self.hunters + j as u32) as usize].ring();
        }
    }
}
