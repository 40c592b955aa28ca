"""`hgmp.Recording`: a recording's ticks as NumPy arrays, the same as its frames say."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hgmp
from hgmp.recording import ABSENT, ASSIGNED, HELD, HIDDEN


def test_arrays_of_a_recorded_mission(cli, tmp_path):
    rec_path, json_path = tmp_path / "m.hgr", tmp_path / "m.json"
    p = cli.run(
        "run", "--transport", "inproc", "--quiet", "--seed", "4", "--set", "mission.iterations=120",
        "--record", str(rec_path), "--json", str(json_path),
    )
    assert p.returncode == 0, p.stderr
    report = json.loads(json_path.read_text())
    rec = hgmp.Recording(rec_path)
    a = len(rec.agents)
    assert rec.agents[:4] == ["hunter_0", "hunter_1", "hunter_2", "hunter_3"]
    assert rec.agents[4:] == ["gatherer_0", "gatherer_1"]
    assert len(rec) == 120 and list(rec.ticks) == list(range(120))
    assert rec.tiles.shape == (120, a) and rec.positions.shape == (120, a, 2)
    assert (rec.positions[..., 0] + rec.positions[..., 1] * rec.width == rec.tiles).all()
    assert rec.alive.all()
    # A step is at most one tile (speeds 1, 4-neighbour moves).
    d = np.abs(np.diff(rec.positions, axis=0)).sum(axis=-1)
    assert d.max() == 1
    # 50 tasks present at every tick (perpetual), in valid states, each on its tile.
    present = rec.task_states != ABSENT
    assert (present.sum(axis=1) == 50).all()
    assert set(np.unique(rec.task_states[present])) <= {HIDDEN, HELD, ASSIGNED}
    assert ((rec.task_tiles >= 0) == present).all()
    assert (np.diff(rec.gathered.astype(np.int64)) >= 0).all()
    assert rec.gathered[-1] == report["mission"]["gathered"]
    assert rec.eta_t[-1] == pytest.approx(report["mission"]["eta_t"])
    assert rec.report == report
    assert rec.cut_short is None


def test_a_file_that_is_no_recording_says_what_replay_says(cli, tmp_path):
    bad = tmp_path / "bad.hgr"
    bad.write_bytes(b"not a recording at all")
    expected = cli.run("replay", str(bad))
    with pytest.raises(ValueError) as e:
        hgmp.Recording(bad)
    assert str(e.value) in expected.stderr
