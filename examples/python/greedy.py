"""The greedy baseline (``allocator = "greedy"``) written in Python: every gatherer with room
claims the announced task nearest to the end of its plan, by path distance (ties: the lower
task id), for an even share. Its missions are the Rust greedy's, byte for byte
(python/tests/test_allocator.py), in-process and as an agent process.

    hgmp.run(config="config/paper.toml", seed=1, allocator=Greedy())
    python -m hgmp.agent gatherer --mission m1 --id 1 --allocator greedy:Greedy
"""

from __future__ import annotations

import math


class Greedy:
    #: The name the mission's ``allocator`` key gets (default: "python").
    name = "py-greedy"

    def decide(self, turn: dict) -> dict | None:
        if turn["room"] == 0:
            return None
        plan = turn["plan"]
        planned = {p["task"] for p in plan}
        # Point 0 is the gatherer's tile, then the plan (its end: point len(plan)), then the board.
        from_end = turn["distances"][len(plan)]
        best = None
        for k, a in enumerate(turn["board"]):
            if a["task"] in planned:
                continue
            d = from_end[1 + len(plan) + k]
            if math.isfinite(d) and (best is None or d < best[0] or (d == best[0] and a["task"] < best[1])):
                best = (d, a["task"], a)
        if best is None:
            return None
        a = best[2]
        return {"claim": {"hunter": a["hunter"], "task": a["task"], "share": 0.5}}
