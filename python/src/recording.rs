//! `hgmp.Recording`'s reader: a recording (`hgmp run --record FILE.hgr`) read by hgmp-record,
//! its ticks turned into flat little-endian arrays that `hgmp/recording.py` shows as NumPy
//! arrays (one row per tick).

use crate::bad_input;
use hgmp_record::format::{RoleRec, TaskStateRec};
use hgmp_record::reader::Recording;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::PathBuf;

/// Task states in `task_states`: not there (not spawned yet, or gathered), ...
const ABSENT: i8 = 0;
/// ... hidden, held by a hunter, assigned to (or claimed by) an agent.
const HIDDEN: i8 = 1;
const HELD: i8 = 2;
const ASSIGNED: i8 = 3;

fn role_name(r: RoleRec) -> &'static str {
    match r {
        RoleRec::Hunter => "hunter",
        RoleRec::Gatherer => "gatherer",
        RoleRec::Generalist => "generalist",
    }
}

/// The recording in `path` as a dict: `agents` (names), `ticks`, `tasks` (the number of task
/// ids), `width`, the arrays' bytes (`tick` u32, `digest` u64, `tile` u32 per agent, `alive` u8
/// per agent, `task_state` i8 per task id, `task_tile` i32 per task id, -1 where absent,
/// `gathered` u32, `eta_t` f64), `report` (the end record's JSON, or None) and `cut_short`.
#[pyfunction]
pub fn read_recording<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let rec = py
        .detach(|| Recording::read_file(&path))
        .map_err(|e| bad_input(e.to_string()))?;
    let agents: Vec<String> = rec
        .header
        .agents
        .iter()
        .map(|a| format!("{}_{}", role_name(a.role), a.index))
        .collect();
    let n = agents.len();
    let tasks = rec
        .frames
        .iter()
        .flat_map(|f| f.tasks.iter().map(|t| t.id as usize + 1))
        .max()
        .unwrap_or(0);
    let ticks = rec.frames.len();
    let (mut tick, mut digest, mut tile, mut alive) = (vec![], vec![], vec![], vec![]);
    let (mut gathered, mut eta) = (vec![], vec![]);
    let mut state = vec![ABSENT; ticks * tasks];
    let mut task_tile = vec![-1i32; ticks * tasks];
    for (i, f) in rec.frames.iter().enumerate() {
        tick.extend(f.tick.to_le_bytes());
        digest.extend(f.digest.to_le_bytes());
        gathered.extend(f.gathered_total.to_le_bytes());
        eta.extend(f.eta_t.to_le_bytes());
        for k in 0..n {
            let a = f.agents.get(k);
            tile.extend(a.map_or(u32::MAX, |a| a.tile).to_le_bytes());
            alive.push(u8::from(a.is_some_and(|a| a.alive)));
        }
        for t in &f.tasks {
            let at = i * tasks + t.id as usize;
            state[at] = match t.state {
                TaskStateRec::Hidden => HIDDEN,
                TaskStateRec::Held(_) => HELD,
                TaskStateRec::Assigned(_) => ASSIGNED,
            };
            task_tile[at] = t.tile as i32;
        }
    }
    let d = PyDict::new(py);
    d.set_item("agents", agents)?;
    d.set_item("ticks", ticks)?;
    d.set_item("tasks", tasks)?;
    d.set_item("width", rec.params.grid_width)?;
    d.set_item("height", rec.params.grid_height)?;
    d.set_item("seed", rec.header.seed)?;
    d.set_item("transport", rec.header.transport.clone())?;
    let bytes = |v: &[u8]| PyBytes::new(py, v);
    d.set_item("tick", bytes(&tick))?;
    d.set_item("digest", bytes(&digest))?;
    d.set_item("tile", bytes(&tile))?;
    d.set_item("alive", bytes(&alive))?;
    d.set_item("gathered", bytes(&gathered))?;
    d.set_item("eta_t", bytes(&eta))?;
    let state: Vec<u8> = state.iter().map(|s| s.to_le_bytes()[0]).collect();
    d.set_item("task_state", bytes(&state))?;
    let task_tile: Vec<u8> = task_tile.iter().flat_map(|t| t.to_le_bytes()).collect();
    d.set_item("task_tile", bytes(&task_tile))?;
    d.set_item("report", rec.end.as_ref().map(|e| e.report_json.clone()))?;
    d.set_item("cut_short", rec.cut_short.clone())?;
    Ok(d)
}
