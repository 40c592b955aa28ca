//! The first stage of a configuration: the TOML tree as serde structs, every key optional and
//! unchecked. Integers are `i64` (what TOML holds) so that a negative or huge value reaches
//! `validate` and is reported as out of range; choices are strings, mapped to enums there.
//! To add a section: a struct here, a field in `RawConfig`, its keys in `keys.rs`, and a
//! function in `validate.rs`.

use serde::Deserialize;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConfig {
    pub scheme: Option<String>,
    #[serde(default)]
    pub grid: RawGrid,
    #[serde(default)]
    pub agents: RawAgents,
    #[serde(default)]
    pub tasks: RawTasks,
    #[serde(default)]
    pub mission: RawMission,
    #[serde(default)]
    pub reward: RawReward,
    #[serde(default)]
    pub hunter: RawHunter,
    #[serde(default)]
    pub gatherer: RawGatherer,
    #[serde(default)]
    pub cost: RawCost,
    #[serde(default)]
    pub map: RawMap,
    #[serde(default)]
    pub auction: RawAuction,
    #[serde(default)]
    pub bargain: RawBargain,
    #[serde(default)]
    pub comms: RawComms,
    #[serde(default)]
    pub runtime: RawRuntime,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGrid {
    pub width: Option<i64>,
    pub height: Option<i64>,
    pub map: Option<String>,
    pub connectivity: Option<i64>,
    pub obstacles: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAgents {
    pub hunters: Option<i64>,
    pub gatherers: Option<i64>,
    pub generalists: Option<i64>,
    pub start: Option<String>,
    #[serde(default)]
    pub speed: RawSpeed,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSpeed {
    pub hunter: Option<i64>,
    pub gatherer: Option<i64>,
    pub generalist: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTasks {
    pub count: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMission {
    pub iterations: Option<i64>,
    pub seed: Option<i64>,
    pub recovery_window: Option<i64>,
    pub perpetual: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawReward {
    pub hunt: Option<f64>,
    pub gather: Option<f64>,
    pub extra: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHunter {
    pub alpha: Option<f64>,
    pub beta: Option<f64>,
    pub sensing_radius: Option<f64>,
    pub patience: Option<i64>,
    pub frontier: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGatherer {
    pub alpha: Option<f64>,
    pub beta: Option<f64>,
    pub queue: Option<i64>,
    pub sensing_radius: Option<f64>,
    pub ordering: Option<String>,
    pub cost_model: Option<String>,
    pub idle: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCost {
    pub rho_hunter: Option<f64>,
    pub rho_gatherer: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMap {
    pub forget_after: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAuction {
    pub price: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBargain {
    pub order: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawComms {
    pub latency_to_hunter: Option<i64>,
    pub latency_to_gatherer: Option<i64>,
    pub loss: Option<f64>,
    pub range: Option<f64>,
    pub board: Option<String>,
    pub timeout: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRuntime {
    pub phase_deadline_ms: Option<i64>,
    pub join_timeout_ms: Option<i64>,
    pub world_timeout_ms: Option<i64>,
    pub spin_us: Option<i64>,
    pub fuse_phases: Option<bool>,
}
