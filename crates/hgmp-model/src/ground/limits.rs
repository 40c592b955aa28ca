//! Every limit of a mission's parameters, stated once: the config reader (`hgmp-config`), the
//! recording reader (`hgmp-record`) and the wire types (`hgmp-proto`, whose fixed-size arrays
//! are sized from these) all use them, and [`Params::check`] is the one test of a whole
//! `Params` against them.

use crate::ground::params::{Allocator, Obstacles, Params, PlanOrdering, Scheme};

/// Tiles along each side of the grid.
pub const GRID_SIDE: (u32, u32) = (1, 4096);
/// Hunters, and gatherers, of a hunter-and-gatherer team (0 allowed in a single-type mission).
pub const TEAM: (u32, u32) = (1, 1024);
/// Generalists of a single-type team.
pub const GENERALISTS: (u32, u32) = (1, 2048);
/// Steps an agent moves per tick.
pub const SPEED: (u32, u32) = (1, 10);
/// Ticks of a mission, of map memory, and of a recovery window (which may be 0).
pub const TICKS: (u32, u32) = (1, 10_000_000);
/// Ticks a holding hunter waits for a partner.
pub const PATIENCE: (u32, u32) = (1, 1_000_000);
/// A gatherer's queue with optimal (Held-Karp, exponential) ordering, and with greedy ordering.
pub const QUEUE_OPTIMAL: (u32, u32) = (1, 10);
pub const QUEUE_GREEDY: (u32, u32) = (1, 64);
/// Certainty and uncertainty margins, alpha and beta.
pub const MARGIN: (f64, f64) = (0.0, 10.0);
/// A hunter's sensing radius (it must see past its own tile), and a gatherer's (> 0).
pub const HUNTER_RADIUS: (f64, f64) = (1.5, 50.0);
pub const GATHERER_RADIUS_MAX: f64 = 50.0;
/// Random obstacles' density, `0 <= p < OBSTACLE_DENSITY_BELOW`.
pub const OBSTACLE_DENSITY_BELOW: f64 = 0.9;

/// The most tiles one step message carries (the fastest agent's steps).
pub const MAX_STEPS: usize = SPEED.1 as usize;
/// The most gatherers a mission has (the wire's participant bit set is sized from it).
pub const MAX_GATHERERS: usize = TEAM.1 as usize;
/// `comms.latency_to_hunter`, `comms.latency_to_gatherer` (ticks).
pub const LATENCY: (u32, u32) = (0, 1000);
/// `comms.timeout` (ticks).
pub const COMMS_TIMEOUT: (u32, u32) = (1, 100_000);
/// `comms.loss`: a probability below this.
pub const LOSS_BELOW: f64 = 1.0;
/// `comms.range` (tiles; above 0).
pub const RANGE_MAX: f64 = 1.0e6;

/// The most entries of one gatherer-to-gatherer message (`PeerMessage::entries`), and the
/// most such messages a gatherer sends in a tick: the wire's slice is sized from them.
pub const MAX_PEER_ENTRIES: usize = 256;
pub const MAX_PEER_MESSAGES: usize = 8;
/// The longest name of a user's allocator.
pub const ALLOCATOR_NAME_MAX: usize = 32;

/// Whether `name` can name a user's allocator: 1 to 32 of `a-z`, `0-9`, `-`, `_`, starting
/// with a letter (it is a config word, a recording's field and a registry key).
pub fn allocator_name_ok(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && name.len() <= ALLOCATOR_NAME_MAX
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
}

/// A parameter outside its limits: the key (as in config files), its value, what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{key}` = {value} is out of range (allowed: {allowed})")]
pub struct LimitError {
    pub key: &'static str,
    pub value: String,
    pub allowed: String,
}

fn int(key: &'static str, v: u32, (lo, hi): (u32, u32)) -> Result<(), LimitError> {
    if (lo..=hi).contains(&v) {
        return Ok(());
    }
    Err(LimitError {
        key,
        value: v.to_string(),
        allowed: format!("{lo}..={hi}"),
    })
}

fn real(key: &'static str, v: f64, ok: bool, allowed: String) -> Result<(), LimitError> {
    if ok && v.is_finite() {
        return Ok(());
    }
    Err(LimitError {
        key,
        value: v.to_string(),
        allowed,
    })
}

fn range(key: &'static str, v: f64, (lo, hi): (f64, f64)) -> Result<(), LimitError> {
    real(key, v, (lo..=hi).contains(&v), format!("{lo}..={hi}"))
}

impl Params {
    /// Whether every parameter is within its limits (a `Params` built by any reader must pass;
    /// what only a built grid can tell, such as enough free tiles, is `World::new`'s to say).
    pub fn check(&self) -> Result<(), LimitError> {
        int("grid.width", self.grid_width, GRID_SIDE)?;
        int("grid.height", self.grid_height, GRID_SIDE)?;
        if let Obstacles::Random { density: d } = self.obstacles {
            let ok = (0.0..OBSTACLE_DENSITY_BELOW).contains(&d);
            real(
                "grid.obstacles",
                d,
                ok,
                format!("0 <= p < {OBSTACLE_DENSITY_BELOW}"),
            )?;
        }
        if let Allocator::Own(name) = &self.allocator
            && !allocator_name_ok(name)
        {
            return Err(LimitError {
                key: "allocator",
                value: format!("{name:?}"),
                allowed: "a built-in allocator or 1 to 32 of a-z, 0-9, - and _, from a letter"
                    .into(),
            });
        }
        match self.scheme {
            Scheme::HunterGatherer => {
                int("agents.hunters", self.hunters, TEAM)?;
                int("agents.gatherers", self.gatherers, TEAM)?;
            }
            Scheme::SingleType => {
                int("agents.hunters", self.hunters, (0, TEAM.1))?;
                int("agents.gatherers", self.gatherers, (0, TEAM.1))?;
                int("agents.generalists", self.generalists, GENERALISTS)?;
            }
        }
        int("agents.speed.hunter", self.speed_hunter, SPEED)?;
        int("agents.speed.gatherer", self.speed_gatherer, SPEED)?;
        int("agents.speed.generalist", self.speed_generalist, SPEED)?;
        let tiles = self.grid_width.saturating_mul(self.grid_height);
        int("tasks.count", self.tasks, (1, tiles.max(1)))?;
        int("mission.iterations", self.iterations, TICKS)?;
        int("map.forget_after", self.forget_after, TICKS)?;
        int(
            "mission.recovery_window",
            self.recovery_window,
            (0, TICKS.1),
        )?;
        int("hunter.patience", self.hunter_patience, PATIENCE)?;
        let queue = match self.gatherer_ordering {
            PlanOrdering::Optimal => QUEUE_OPTIMAL,
            PlanOrdering::Greedy => QUEUE_GREEDY,
        };
        int("gatherer.queue", self.gatherer_queue, queue)?;
        range("hunter.alpha", self.hunter_margins.alpha, MARGIN)?;
        range("hunter.beta", self.hunter_margins.beta, MARGIN)?;
        range("gatherer.alpha", self.gatherer_margins.alpha, MARGIN)?;
        range("gatherer.beta", self.gatherer_margins.beta, MARGIN)?;
        range(
            "hunter.sensing_radius",
            self.hunter_sensing_radius,
            HUNTER_RADIUS,
        )?;
        let r = self.gatherer_sensing_radius;
        real(
            "gatherer.sensing_radius",
            r,
            r > 0.0 && r <= GATHERER_RADIUS_MAX,
            format!("0 < r <= {GATHERER_RADIUS_MAX}"),
        )?;
        let c = &self.comms;
        int("comms.latency_to_hunter", c.latency_to_hunter, LATENCY)?;
        int("comms.latency_to_gatherer", c.latency_to_gatherer, LATENCY)?;
        int("comms.timeout", c.timeout, COMMS_TIMEOUT)?;
        real(
            "comms.loss",
            c.loss,
            (0.0..LOSS_BELOW).contains(&c.loss),
            format!("0 <= p < {LOSS_BELOW}"),
        )?;
        if let Some(r) = c.range {
            real(
                "comms.range",
                r,
                r > 0.0 && r <= RANGE_MAX,
                format!("0 < r <= {RANGE_MAX} (leave it out for unlimited)"),
            )?;
        }
        for (key, v) in [
            ("reward.hunt", self.reward_hunt),
            ("reward.gather", self.reward_gather),
            ("reward.extra", self.reward_extra),
            ("cost.rho_hunter", self.rho_hunter),
            ("cost.rho_gatherer", self.rho_gatherer),
        ] {
            real(key, v, v >= 0.0, ">= 0".into())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_passes_and_each_limit_is_named() {
        Params::paper().check().unwrap();
        let mut p = Params::paper();
        p.gatherer_sensing_radius = 0.0;
        let e = p.check().unwrap_err();
        assert_eq!(e.key, "gatherer.sensing_radius");
        let mut p = Params::paper();
        p.gatherer_queue = 11;
        assert_eq!(
            p.check().unwrap_err().to_string(),
            "`gatherer.queue` = 11 is out of range (allowed: 1..=10)"
        );
        p.gatherer_ordering = PlanOrdering::Greedy;
        p.check().unwrap();
        let mut p = Params::paper();
        p.hunter_margins.beta = f64::NAN;
        assert_eq!(p.check().unwrap_err().key, "hunter.beta");
    }
}
