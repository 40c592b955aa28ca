//! The second stage: the given values to the validated `Mission`, the paper's values
//! (`Params::paper()`) and `Runtime::default()` for keys left out. Every key its codec can read
//! alone is read in the table's order; then the rules between keys read the rest (the grid, the
//! team, the tasks, the queue, the costs' weights, the negotiation's timeout). After this the
//! model and the runtime trust the values.

use std::path::Path;

use hgmp_model::comms::Comms;
use hgmp_model::limits;
use hgmp_model::params::{Params, PlanOrdering, Scheme};

use crate::Mission;
use crate::error::{ConfigError, Origins};
use crate::fields::Fields;
use crate::grid::{self, GridSpec};
use crate::raw::Raw;
use crate::table::{KEYS, MAX_TASKS};

pub(crate) fn validate(
    raw: &Raw,
    origins: &Origins,
    base_dir: &Path,
) -> Result<Mission, ConfigError> {
    let f = Fields { origins };
    let mut m = Mission::defaults();
    for key in KEYS {
        key.read(raw, &f, &mut m)?;
    }
    let p = &mut m.params;
    let grid = grid::resolve(raw, &f, base_dir, p)?;
    team(raw, &f, p)?;
    allocator_fits_scheme(&f, p)?;
    p.tasks = tasks(raw.int("tasks.count"), &grid, &f, p.tasks)?;
    p.gatherer_queue = queue(raw, &f, p)?;
    if p.rho_hunter == 0.0 && p.rho_gatherer == 0.0 {
        return Err(f.conflict(
            &["cost.rho_hunter", "cost.rho_gatherer"],
            "`cost.rho_hunter` and `cost.rho_gatherer` are both 0; at least one must be above 0"
                .to_owned(),
        ));
    }
    p.comms.timeout = timeout(raw, &f, &p.comms)?;
    Ok(m)
}

/// `agents.hunters`, `agents.gatherers` and `agents.generalists`, whose ranges and default
/// depend on the scheme and on each other.
fn team(raw: &Raw, f: &Fields<'_>, p: &mut Params) -> Result<(), ConfigError> {
    // The single-type baseline runs generalists only, so its hunter and gatherer counts may be 0.
    let (lo, note) = match p.scheme {
        Scheme::HunterGatherer => (1, r#" with scheme = "hunter-gatherer""#),
        Scheme::SingleType => (0, r#" with scheme = "single-type""#),
    };
    let rule = &["scheme"];
    let team =
        |key, default| f.uint_ruled(key, raw.int(key), default, lo..=limits::TEAM.1, note, rule);
    p.hunters = team("agents.hunters", p.hunters)?;
    p.gatherers = team("agents.gatherers", p.gatherers)?;
    p.generalists = f.uint_labelled(
        "agents.generalists",
        raw.int("agents.generalists"),
        p.hunters + p.gatherers,
        "default: hunters + gatherers",
        limits::GENERALISTS.0..=limits::GENERALISTS.1,
        "",
    )?;
    Ok(())
}

/// A non-default allocator needs hunters and gatherers: the single-type scheme has neither.
fn allocator_fits_scheme(f: &Fields<'_>, p: &Params) -> Result<(), ConfigError> {
    if p.scheme == Scheme::SingleType && !p.allocator.is_scheme() {
        return Err(f.conflict(
            &["allocator", "scheme"],
            format!(
                "`allocator` = {:?} needs scheme = \"hunter-gatherer\": with scheme = \"single-type\" \
                 the generalists gather what they find themselves and nothing is allocated; \
                 leave `allocator` out or set scheme = \"hunter-gatherer\"",
                p.allocator.name()
            ),
        ));
    }
    Ok(())
}

/// The keys that bound the number of tasks.
const GRID_KEYS: &[&str] = &["grid.map", "grid.width", "grid.height", "grid.obstacles"];

/// `tasks.count`: fewer than the grid's free tiles.
fn tasks(
    count: Option<i64>,
    grid: &GridSpec,
    f: &Fields<'_>,
    default: u32,
) -> Result<u32, ConfigError> {
    let max = u32::try_from(grid.max_tasks.min(u64::from(MAX_TASKS))).unwrap_or(MAX_TASKS);
    if max == 0 {
        let shown = count.map_or_else(|| format!("{default} (default)"), |c| c.to_string());
        let allowed = format!("none: the count must be {}", grid.max_tasks_reason);
        let mut keys = vec!["tasks.count"];
        keys.extend_from_slice(GRID_KEYS);
        return Err(ConfigError::OutOfRange {
            origin: f.origins.of_any(&keys),
            key: "tasks.count".to_owned(),
            value: shown,
            allowed,
        });
    }
    let note = if max < MAX_TASKS {
        format!(", {}", grid.max_tasks_reason)
    } else {
        String::new()
    };
    f.uint_ruled("tasks.count", count, default, 1..=max, &note, GRID_KEYS)
}

/// `gatherer.queue`: Held-Karp is exponential in the queue; greedy ordering allows longer plans.
fn queue(raw: &Raw, f: &Fields<'_>, p: &Params) -> Result<u32, ConfigError> {
    let (max_queue, note) = match p.gatherer_ordering {
        PlanOrdering::Optimal => (
            limits::QUEUE_OPTIMAL.1,
            r#" with gatherer.ordering = "optimal""#,
        ),
        PlanOrdering::Greedy => (
            limits::QUEUE_GREEDY.1,
            r#" with gatherer.ordering = "greedy""#,
        ),
    };
    f.uint_ruled(
        "gatherer.queue",
        raw.int("gatherer.queue"),
        p.gatherer_queue,
        1..=max_queue,
        note,
        &["gatherer.ordering"],
    )
}

/// `comms.timeout`, whose default follows the latencies.
fn timeout(raw: &Raw, f: &Fields<'_>, c: &Comms) -> Result<u32, ConfigError> {
    f.uint_labelled(
        "comms.timeout",
        raw.int("comms.timeout"),
        Comms::default_timeout(c.latency_to_hunter, c.latency_to_gatherer),
        "default: latency_to_hunter + latency_to_gatherer + 1",
        limits::COMMS_TIMEOUT.0..=limits::COMMS_TIMEOUT.1,
        "",
    )
}
