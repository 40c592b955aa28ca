//! The core of `hgmp.env`'s PettingZoo environment: a mission stepped tick by tick
//! (`hgmp_engine::stepping`), the controlled agents' moves taken from an action per agent, and
//! after each tick every controlled agent's observation, reward and status written into one
//! byte buffer whose layout `hgmp/env.py` reads as NumPy views (`observe.rs`).

use crate::allocator::{Failure, PyAllocator};
use crate::bad_input;
use crate::missions;
use crate::observe::{Frame, Layout};
use hgmp_engine::alloc::Registry;
use hgmp_engine::stepping::Stepper;
use hgmp_model::fault_plan::FaultPlan;
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;

/// An action: the scheme's own step.
pub const DEFAULT: u8 = 0;
/// An action: stay on the tile.
pub const STAY: u8 = 1;

/// A mission whose controlled agents move as they are told (`step`).
#[pyclass(module = "hgmp._hgmp", unsendable)]
pub struct EnvCore {
    params: Params,
    /// What the mission was read from, to read it again with another seed: the fault plan
    /// draws its random targets from the mission's seed, as `hgmp run` does.
    config: Option<PathBuf>,
    overrides: Vec<String>,
    faults: Vec<String>,
    /// The fault plan of the mission that `reset` starts (none: nothing planned).
    plan: Option<FaultPlan>,
    layout: Layout,
    stepper: Option<Stepper>,
    frame: Frame,
    /// The built-in allocators, and the Python one the mission may decide by.
    registry: Registry,
    failure: Failure,
}

/// `hunter_0`, `gatherer_1`, `generalist_5`: an agent's name in the environment.
pub fn name(id: AgentId) -> String {
    let role = match id.role {
        Role::Hunter => "hunter",
        Role::Gatherer => "gatherer",
        Role::Generalist => "generalist",
    };
    format!("{role}_{}", id.index)
}

/// The slots (sender order) of the agents `controlled` names: roles (`hunter`) or agents
/// (`hunter_0`), in sender order whatever the order of the names.
fn controlled_slots(params: &Params, controlled: &[String]) -> Result<Vec<usize>, String> {
    let agents = params.agents();
    let names: Vec<String> = agents.iter().map(|&id| name(id)).collect();
    let mut slots = Vec::new();
    for c in controlled {
        let matched: Vec<usize> = (0..agents.len())
            .filter(|&k| names[k] == *c || names[k].rsplit_once('_').is_some_and(|(r, _)| r == c))
            .collect();
        if matched.is_empty() {
            return Err(format!(
                "controlled: {c:?} names no agent of this mission (its agents: {}; or a role)",
                names.join(", ")
            ));
        }
        slots.extend(matched);
    }
    slots.sort_unstable();
    slots.dedup();
    if slots.is_empty() {
        return Err("controlled: no agent named: give roles (hunter) or agents (hunter_0)".into());
    }
    Ok(slots)
}

#[pymethods]
impl EnvCore {
    /// The mission of `config` and `overrides` (checked as `hgmp run --transport inproc` checks
    /// them), the agents `controlled` names acting, with a `window` x `window` view of the map.
    /// With `allocator` (its name and the Python object), the gatherers decide by it; `faults`
    /// (`--fault` lines) are played with the config's as `hgmp run --transport inproc` plays
    /// them.
    #[new]
    #[pyo3(signature = (config, overrides, controlled, window, allocator=None, faults=Vec::new()))]
    fn new(
        py: Python<'_>,
        config: Option<PathBuf>,
        overrides: Vec<String>,
        controlled: Vec<String>,
        window: u32,
        allocator: Option<(String, Py<PyAny>)>,
        faults: Vec<String>,
    ) -> PyResult<Self> {
        let (params, plan) =
            missions::checked_plan(config.as_deref(), &overrides, &faults).map_err(bad_input)?;
        missions::check_world(&params).map_err(bad_input)?;
        let (registry, failure) = match allocator {
            Some((name, object)) => PyAllocator { name, object }
                .registry(py)
                .map_err(bad_input)?,
            None => (Registry::built_in(), Failure::default()),
        };
        registry
            .check(&params)
            .map_err(|e| bad_input(missions::allocator_error(e)))?;
        if window.is_multiple_of(2) || window > 255 {
            return Err(bad_input(format!(
                "window: {window} is not an odd number of tiles from 1 to 255"
            )));
        }
        let slots = controlled_slots(&params, &controlled).map_err(bad_input)?;
        let layout = Layout::new(&params, slots, window);
        let frame = Frame::new(&layout);
        Ok(EnvCore {
            params,
            config,
            overrides,
            faults,
            plan,
            layout,
            stepper: None,
            frame,
            registry,
            failure,
        })
    }

    /// Every agent's name, in sender order.
    fn agent_names(&self) -> Vec<String> {
        self.params.agents().into_iter().map(name).collect()
    }

    /// The controlled agents' slots among [`EnvCore::agent_names`].
    fn controlled(&self) -> Vec<usize> {
        self.layout.slots.clone()
    }

    /// (width, height, window, moves, iterations, plan_max, board_max, frame_bytes).
    fn layout(&self) -> (u32, u32, u32, u32, u32, u32, u32, usize) {
        let l = &self.layout;
        (
            self.params.grid_width,
            self.params.grid_height,
            l.window,
            l.moves() as u32,
            self.params.iterations,
            l.plan_max,
            l.board_max,
            l.frame_bytes(),
        )
    }

    /// The seed of the mission that `reset` starts (the config's, until a reset sets one).
    fn seed(&self) -> u64 {
        self.params.seed
    }

    /// A new mission (with `seed`, if given), at the moves of its first tick: its frame.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyBytes>> {
        if let Some(seed) = seed {
            self.params.seed = seed;
            if self.plan.is_some() {
                let mut sets = self.overrides.clone();
                sets.push(format!("mission.seed={seed}"));
                let (_, plan) = missions::checked_plan(self.config.as_deref(), &sets, &self.faults)
                    .map_err(bad_input)?;
                self.plan = plan;
            }
        }
        let mut stepper = Stepper::playing(&self.params, &self.registry, self.plan.clone())
            .map_err(|e| bad_input(e.to_string()))?;
        if let Some(e) = self.failure.take(py) {
            return Err(e);
        }
        // As `hgmp run` checks it, so that the report is the same.
        stepper.check_every_tick(true);
        self.frame.reset(&self.layout, &stepper);
        self.frame.write(&self.layout, &stepper, &[]);
        self.stepper = Some(stepper);
        Ok(PyBytes::new(py, self.frame.bytes()))
    }

    /// One tick with `actions`, one byte per controlled agent (`DEFAULT`, `STAY`, or 2 + a
    /// direction of `hgmp.env.MOVES`): the frame after it.
    fn step<'py>(&mut self, py: Python<'py>, actions: &[u8]) -> PyResult<Bound<'py, PyBytes>> {
        let Some(stepper) = self.stepper.as_mut() else {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "step before reset: call reset() first",
            ));
        };
        if actions.len() != self.layout.slots.len() {
            return Err(bad_input(format!(
                "{} actions for {} controlled agents",
                actions.len(),
                self.layout.slots.len()
            )));
        }
        let last = self.layout.moves() as u8 + 1;
        if let Some(a) = actions.iter().find(|&&a| a > last) {
            return Err(bad_input(format!(
                "action {a}: not DEFAULT (0), STAY (1) or a move (2 to {last})"
            )));
        }
        for (&slot, &a) in self.layout.slots.iter().zip(actions) {
            let to = match a {
                DEFAULT => continue,
                STAY => None,
                // Off the grid: the agent stays.
                _ => self.layout.target(stepper, slot, a - 2),
            };
            // A move into a wall or by a holding hunter: the agent stays too.
            let _ = stepper.choose_move(slot, to);
        }
        let mut lost = Vec::new();
        stepper.advance(|w| lost.clone_from(&w.last_tick().lost));
        if let Some(e) = self.failure.take(py) {
            self.stepper = None;
            return Err(e);
        }
        self.frame.write(&self.layout, stepper, &lost);
        Ok(PyBytes::new(py, self.frame.bytes()))
    }

    /// The report of the mission so far as `hgmp run --json` writes it (after the last tick:
    /// the mission's).
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let Some(stepper) = &self.stepper else {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "report before reset: call reset() first",
            ));
        };
        crate::pyjson::loads(py, &missions::compact_json(&self.params, &stepper.report()))
    }
}
