"""``Recording``: the ticks of a recording (``hgmp run --record FILE.hgr``) as NumPy arrays."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from hgmp import _hgmp

#: ``task_states`` values: a task id not there at that tick (not spawned yet, or gathered), ...
ABSENT = 0
#: ... hidden (no one has sensed it), held by its hunter, assigned to (claimed by) an agent.
HIDDEN = 1
HELD = 2
ASSIGNED = 3


class Recording:
    """A recording read whole. Arrays have one row per tick (the world at the end of it):

    - ``ticks`` (T,) the tick numbers; ``digests`` (T,) ``World::digest`` after each;
    - ``tiles`` (T, A) each agent's tile, ``positions`` (T, A, 2) the same as (x, y);
      ``alive`` (T, A); agents in the order of ``agents`` (``hunter_0``, ...);
    - ``task_states`` (T, K) by task id (``ABSENT``, ``HIDDEN``, ``HELD``, ``ASSIGNED``) and
      ``task_tiles`` (T, K), -1 where absent;
    - ``gathered`` (T,) tasks gathered so far, ``eta_t`` (T,).

    ``report`` is the final report as ``--json`` writes it (None if the mission did not end),
    ``cut_short`` why the file ends early, if it does. A file that is not a readable recording
    raises ValueError with the message of ``hgmp replay``."""

    def __init__(self, path: Any):
        d = _hgmp.read_recording(os.fspath(path))
        t, a, k = d["ticks"], len(d["agents"]), d["tasks"]
        self.path = os.fspath(path)
        self.agents: list[str] = list(d["agents"])
        self.width: int = d["width"]
        self.height: int = d["height"]
        self.seed: int = d["seed"]
        self.transport: str = d["transport"]
        self.ticks = np.frombuffer(d["tick"], "<u4")
        self.digests = np.frombuffer(d["digest"], "<u8")
        self.tiles = np.frombuffer(d["tile"], "<u4").reshape(t, a)
        self.positions = np.stack([self.tiles % self.width, self.tiles // self.width], axis=-1).astype(np.int32)
        self.alive = np.frombuffer(d["alive"], np.uint8).reshape(t, a).astype(bool)
        self.task_states = np.frombuffer(d["task_state"], np.int8).reshape(t, k)
        self.task_tiles = np.frombuffer(d["task_tile"], "<i4").reshape(t, k)
        self.gathered = np.frombuffer(d["gathered"], "<u4")
        self.eta_t = np.frombuffer(d["eta_t"], "<f8")
        self.report = None if d["report"] is None else json.loads(d["report"])
        self.cut_short = d["cut_short"]

    def __len__(self) -> int:
        return len(self.ticks)

    def __repr__(self) -> str:
        return f"Recording({self.path!r}: {len(self)} ticks, {len(self.agents)} agents)"
