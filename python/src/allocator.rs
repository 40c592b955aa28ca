//! A Python object as the gatherer-side allocator of a mission (`docs/allocators.md`, "From
//! Python"): registered under its name, it gives each gatherer its own copy, whose `decide` gets
//! the gatherer's turn as plain Python data and answers its decision. The GIL is held only inside
//! those calls. What Python raises (or a decision that is not one) is kept as the mission's
//! failure, and the mission stops at the end of that tick with an `AllocatorError` naming it.

use hgmp_engine::alloc::Registry;
use hgmp_model::allocator::{Decision, GathererAllocator, Setup, Turn};
use hgmp_model::messages::{Claim, PeerEntry, PeerMessage};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyType};
use std::sync::{Arc, Mutex};

pyo3::create_exception!(
    hgmp,
    AllocatorError,
    pyo3::exceptions::PyRuntimeError,
    "A Python allocator raised, or answered something that is not a decision: the mission stopped."
);

/// The first failure of a mission's Python allocators: the message naming the method, and what
/// Python raised (the `AllocatorError`'s cause). In an agent process (`leave`), the failure
/// also makes the process leave the mission, as SIGTERM does.
#[derive(Clone, Default)]
pub struct Failure {
    first: Arc<Mutex<Option<(String, PyErr)>>>,
    leave: bool,
}

impl Failure {
    /// The failures of an agent process's allocator, which then leaves the mission.
    pub fn leaving() -> Self {
        Failure {
            leave: true,
            ..Failure::default()
        }
    }

    fn set(&self, py: Python<'_>, what: String, err: PyErr) {
        let mut slot = self.first.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_some() {
            return;
        }
        *slot = Some((what, err));
        drop(slot);
        if self.leave {
            // The agent runtime leaves on SIGTERM (iceoryx2's handler); if even this fails,
            // the gatherer claims nothing more until the mission ends, then says why.
            let term = py
                .import("os")
                .and_then(|os| os.call_method1("kill", (std::process::id(), 15)));
            if let Err(e) = term {
                eprintln!(
                    "warning: the Python allocator failed, and this process could not leave: {e}"
                );
            }
        }
    }

    /// Whether an allocator failed.
    pub fn failed(&self) -> bool {
        self.first
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_some()
    }

    /// The failure as the `AllocatorError` to raise (its cause: what Python raised), if any.
    pub fn take(&self, py: Python<'_>) -> Option<PyErr> {
        let (what, cause) = self
            .first
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()?;
        let err = AllocatorError::new_err(what);
        err.set_cause(py, Some(cause));
        Some(err)
    }
}

/// A Python allocator as a mission gets it: its name and the object (an instance with a
/// `decide` method, copied for each gatherer, or a class, called for each).
pub struct PyAllocator {
    pub name: String,
    pub object: Py<PyAny>,
}

/// What builds each gatherer's allocator.
pub type Maker = Box<dyn Fn(&Setup) -> Box<dyn GathererAllocator> + Send + Sync>;

impl PyAllocator {
    /// What builds each gatherer's own object, its failures going to `failure`.
    pub fn maker(&self, py: Python<'_>, failure: &Failure) -> Maker {
        let object = self.object.clone_ref(py);
        let (name, slot) = (self.name.clone(), failure.clone());
        Box::new(move |setup| {
            Box::new(Python::attach(|py| build(py, &name, &object, setup, &slot)))
        })
    }

    /// A registry of the built-in allocators and this one, and the slot its failures go to.
    pub fn registry(&self, py: Python<'_>) -> Result<(Registry, Failure), String> {
        let failure = Failure::default();
        let make = self.maker(py, &failure);
        let mut registry = Registry::built_in();
        registry
            .register(&self.name, make)
            .map_err(|e| format!("allocator: {e}"))?;
        Ok((registry, failure))
    }
}

/// One gatherer's allocator: its Python object (none once it failed: it then decides nothing).
struct Gatherer {
    name: String,
    object: Option<Py<PyAny>>,
    failure: Failure,
}

/// The failure's words: which allocator, which method, for which gatherer.
fn what(
    name: &str,
    object: &Bound<'_, PyAny>,
    method: &str,
    gatherer: u32,
    tick: Option<u32>,
) -> String {
    let class = type_name(object);
    let when = tick.map_or_else(String::new, |t| format!(" at tick {t}"));
    format!("allocator {name:?}: {class}.{method} failed for gatherer {gatherer}{when}")
}

/// Gatherer `setup.gatherer`'s own object: the class called, or the instance copied; then its
/// `start(setup)`, if it has one.
fn build(
    py: Python<'_>,
    name: &str,
    object: &Py<PyAny>,
    setup: &Setup,
    failure: &Failure,
) -> Gatherer {
    let mut gatherer = Gatherer {
        name: name.to_owned(),
        object: None,
        failure: failure.clone(),
    };
    let object = object.bind(py);
    let g = setup.gatherer;
    let made = if object.is_instance_of::<PyType>() {
        let class = object
            .getattr("__name__")
            .map_or_else(|_| "?".into(), |n| n.to_string());
        object.call0().map_err(|e| {
            let what = format!("allocator {name:?}: {class}() failed for gatherer {g}");
            failure.set(py, what, e);
        })
    } else {
        py.import("copy")
            .and_then(|copy| copy.getattr("deepcopy")?.call1((object,)))
            .map_err(|e| {
                let class = type_name(object);
                let what =
                    format!("allocator {name:?}: copying the {class} failed for gatherer {g}");
                failure.set(py, what, e);
            })
    };
    let Ok(own) = made else {
        return gatherer;
    };
    match start(py, &own, setup) {
        Ok(()) => gatherer.object = Some(own.unbind()),
        Err(e) => failure.set(py, what(name, &own, "start", g, None), e),
    }
    gatherer
}

/// `start(setup)` of a gatherer's object, if it has one.
fn start(py: Python<'_>, own: &Bound<'_, PyAny>, setup: &Setup) -> PyResult<()> {
    let Some(start) = own.getattr_opt("start")? else {
        return Ok(());
    };
    let s = PyDict::new(py);
    s.set_item("gatherer", setup.gatherer)?;
    s.set_item("gatherers", setup.gatherers)?;
    s.set_item("hunters", setup.hunters)?;
    s.set_item("queue", setup.queue)?;
    s.set_item("seed", setup.seed)?;
    start.call1((s,))?;
    Ok(())
}

impl GathererAllocator for Gatherer {
    fn decide(&mut self, turn: &Turn) -> Decision {
        let Some(object) = &self.object else {
            return Decision::default();
        };
        let decided = Python::attach(|py| {
            let object = object.bind(py);
            let answer = turn_to_py(py, turn).and_then(|t| object.call_method1("decide", (t,)));
            answer.and_then(|a| decision_from_py(&a)).map_err(|e| {
                let what = what(&self.name, object, "decide", turn.gatherer, Some(turn.tick));
                self.failure.set(py, what, e);
            })
        });
        decided.unwrap_or_else(|()| {
            self.object = None;
            Decision::default()
        })
    }
}

/// The turn as `decide` gets it: dicts of ints, floats and bools, lists, and `distances` as a
/// list of rows.
fn turn_to_py<'py>(py: Python<'py>, turn: &Turn) -> PyResult<Bound<'py, PyDict>> {
    let t = PyDict::new(py);
    for (k, v) in [
        ("tick", turn.tick),
        ("gatherer", turn.gatherer),
        ("gatherers", turn.gatherers),
        ("width", turn.width),
        ("tile", turn.tile),
        ("room", turn.room),
    ] {
        t.set_item(k, v)?;
    }
    let plan = PyList::empty(py);
    for p in &turn.plan {
        let d = PyDict::new(py);
        d.set_item("task", p.task)?;
        d.set_item("tile", p.tile)?;
        plan.append(d)?;
    }
    t.set_item("plan", plan)?;
    let board = PyList::empty(py);
    for a in &turn.board {
        let d = PyDict::new(py);
        d.set_item("hunter", a.hunter)?;
        d.set_item("task", a.task)?;
        d.set_item("tile", a.tile)?;
        d.set_item("cost", a.cost)?;
        d.set_item("first_posted", a.first_posted)?;
        board.append(d)?;
    }
    t.set_item("board", board)?;
    let messages = PyList::empty(py);
    for m in &turn.messages {
        let d = PyDict::new(py);
        d.set_item("from", m.from)?;
        d.set_item("to", m.to)?;
        let entries = PyList::empty(py);
        for e in &m.entries {
            let x = PyDict::new(py);
            x.set_item("task", e.task)?;
            x.set_item("agent", e.agent)?;
            x.set_item("tick", e.tick)?;
            x.set_item("value", e.value)?;
            entries.append(x)?;
        }
        d.set_item("entries", entries)?;
        messages.append(d)?;
    }
    t.set_item("messages", messages)?;
    let settled = PyList::empty(py);
    for s in &turn.settled {
        let d = PyDict::new(py);
        d.set_item("task", s.task)?;
        d.set_item("agreed", s.agreed)?;
        settled.append(d)?;
    }
    t.set_item("settled", settled)?;
    let n = turn.points();
    let rows = PyList::empty(py);
    for row in turn.distances.chunks(n.max(1)) {
        rows.append(PyList::new(py, row)?)?;
    }
    t.set_item("distances", rows)?;
    Ok(t)
}

/// A decision as `decide` returns it: None (nothing), or a dict of `claim` (None or a dict of
/// `hunter`, `task`, `share`) and `messages` (dicts of `to`, None for all, and `entries`). An
/// unknown key is refused: a misspelt one would be a decision silently not taken.
fn decision_from_py(answer: &Bound<'_, PyAny>) -> PyResult<Decision> {
    if answer.is_none() {
        return Ok(Decision::default());
    }
    let d = answer.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "decide returned a {}, not a dict (or None)",
            type_name(answer)
        ))
    })?;
    only_keys(d, "the decision", &["claim", "messages"])?;
    let mut decision = Decision::default();
    if let Some(c) = d.get_item("claim")?
        && !c.is_none()
    {
        let c = dict(&c, "a claim")?;
        only_keys(c, "the claim", &["hunter", "task", "share"])?;
        decision.claim = Some(Claim {
            hunter: number(c, "a claim", "hunter")?,
            task: number(c, "a claim", "task")?,
            share_gatherer: float(c, "a claim", "share")?,
        });
    }
    if let Some(ms) = d.get_item("messages")?
        && !ms.is_none()
    {
        for m in ms.try_iter()? {
            let m = m?;
            let m = dict(&m, "a message")?;
            only_keys(m, "a message", &["to", "entries"])?;
            let to = match m.get_item("to")? {
                Some(to) if !to.is_none() => {
                    Some(to.extract::<u32>().map_err(|e| bad("a message", "to", e))?)
                }
                _ => None,
            };
            let mut entries = Vec::new();
            if let Some(es) = m.get_item("entries")? {
                for e in es.try_iter()? {
                    let e = e?;
                    let e = dict(&e, "an entry")?;
                    only_keys(e, "an entry", &["task", "agent", "tick", "value"])?;
                    entries.push(PeerEntry {
                        task: number(e, "an entry", "task")?,
                        agent: number(e, "an entry", "agent")?,
                        tick: number(e, "an entry", "tick")?,
                        value: float(e, "an entry", "value")?,
                    });
                }
            }
            decision.messages.push(PeerMessage {
                from: 0,
                to,
                entries,
            });
        }
    }
    Ok(decision)
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

fn dict<'a, 'py>(v: &'a Bound<'py, PyAny>, what: &str) -> PyResult<&'a Bound<'py, PyDict>> {
    v.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "decide returned {what} that is a {}, not a dict",
            type_name(v)
        ))
    })
}

fn only_keys(d: &Bound<'_, PyDict>, what: &str, known: &[&str]) -> PyResult<()> {
    for k in d.keys() {
        let k: String = k.str()?.to_string();
        if !known.contains(&k.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "decide returned {what} with the key {k:?} (its keys: {})",
                known.join(", ")
            )));
        }
    }
    Ok(())
}

fn value<'py>(d: &Bound<'py, PyDict>, what: &str, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| PyTypeError::new_err(format!("decide returned {what} without {key:?}")))
}

/// A whole number from 0 to 2^32 - 1 (a task, an agent, a tick).
fn number(d: &Bound<'_, PyDict>, what: &str, key: &str) -> PyResult<u32> {
    value(d, what, key)?
        .extract::<u32>()
        .map_err(|e| bad(what, key, e))
}

/// A float (an int is one too).
fn float(d: &Bound<'_, PyDict>, what: &str, key: &str) -> PyResult<f64> {
    value(d, what, key)?
        .extract::<f64>()
        .map_err(|e| bad(what, key, e))
}

fn bad(what: &str, key: &str, e: PyErr) -> PyErr {
    PyTypeError::new_err(format!(
        "decide returned {what} whose {key:?} is not one: {e}"
    ))
}
