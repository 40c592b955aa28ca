//! What the viewer knows of the mission it watches, updated by each frame received.

use crate::Failure;
use hgmp_model::grid::Grid;
use hgmp_model::messages::AgentId;
use hgmp_model::params::Params;
use hgmp_record::format::{Frame, KindRec};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How many agreements and faults the view keeps.
pub(super) const RECENT: usize = 8;

/// What the viewer knows: the mission's shape and the frames received so far.
pub struct WatchState {
    pub mission: String,
    pub params: Params,
    pub grid: Grid,
    pub agents: Vec<AgentId>,
    pub frame: Option<Frame>,
    pub frames_received: u64,
    pub agreements: VecDeque<String>,
    pub faults: VecDeque<String>,
    pub finished: bool,
    /// A terminal the user types into (`q` quits); false for `--headless`, whose screen is
    /// printed once and has no keys.
    pub interactive: bool,
    pub(super) rate: VecDeque<(Instant, u32)>,
    pub(super) latency_last: Option<Duration>,
    pub(super) latency_sum: Duration,
}

impl WatchState {
    pub fn new(mission: &str, params: Params) -> Result<Self, Failure> {
        let grid = hgmp_model::world::build_grid(&params)
            .map_err(|e| Failure::Input(format!("mission {mission}: {e}")))?;
        Ok(WatchState {
            interactive: true,
            mission: mission.into(),
            agents: params.agents(),
            params,
            grid,
            frame: None,
            frames_received: 0,
            agreements: VecDeque::new(),
            faults: VecDeque::new(),
            finished: false,
            rate: VecDeque::new(),
            latency_last: None,
            latency_sum: Duration::ZERO,
        })
    }

    pub(super) fn name(&self, slot: u32) -> String {
        self.agents
            .get(slot as usize)
            .map_or_else(|| format!("slot {slot}"), |a| a.to_string())
    }

    /// Take one received frame.
    pub fn apply(&mut self, f: Frame, latency: Duration, now: Instant) {
        for a in &f.agreements {
            let kind = match a.kind {
                KindRec::Bargain => "bargain",
                KindRec::Auction => "auction",
                KindRec::Claim => "claim",
            };
            push(
                &mut self.agreements,
                format!(
                    "t{} hunter:{} -> gatherer:{} task {} {kind} P^h {:.2} P^g {:.2}",
                    f.tick, a.hunter, a.gatherer, a.task, a.share_hunter, a.share_gatherer
                ),
            );
        }
        for &slot in &f.lost {
            let who = self.name(slot);
            push(
                &mut self.faults,
                format!("t{} {who} lost; its tasks went back to hidden", f.tick),
            );
        }
        self.rate.push_back((now, f.tick));
        while self.rate.len() > 2 && now.duration_since(self.rate[0].0) > Duration::from_secs(2) {
            self.rate.pop_front();
        }
        self.frames_received += 1;
        self.latency_last = Some(latency);
        self.latency_sum += latency;
        self.frame = Some(f);
    }

    pub(super) fn tick_rate(&self) -> f64 {
        match (self.rate.front(), self.rate.back()) {
            (Some(a), Some(b)) if b.0 > a.0 => {
                (b.1 - a.1) as f64 / b.0.duration_since(a.0).as_secs_f64()
            }
            _ => 0.0,
        }
    }
}

fn push(q: &mut VecDeque<String>, s: String) {
    q.push_front(s);
    q.truncate(RECENT);
}
