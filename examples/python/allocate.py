"""A mission whose gatherers decide in Python, next to the built-in allocators: the Python greedy
(greedy.py) gives the Rust greedy's mission exactly, and a Python allocator of one's own
(Nearest, below: the greedy that does not walk past a detour) is one class more.

    python examples/python/allocate.py [SEED]

Prints one line per allocator: tasks gathered, the team's distance, the claims booked and
refused; the last line says whether the Python greedy's report is the Rust greedy's.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hgmp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from greedy import Greedy  # noqa: E402


class Nearest(Greedy):
    """The greedy, but a gatherer claims no task more than ``limit`` tiles from the end of its
    plan (it waits for a nearer one)."""

    name = "nearest"

    def __init__(self, limit: float = 25.0):
        self.limit = limit

    def decide(self, turn):
        d = super().decide(turn)
        if d is None:
            return None
        k = next(i for i, a in enumerate(turn["board"]) if a["task"] == d["claim"]["task"])
        plan = turn["plan"]
        return d if turn["distances"][len(plan)][1 + len(plan) + k] <= self.limit else None


def line(label: str, report: dict) -> str:
    m = report["mission"]
    a = m.get("allocation") or {}
    refused = sum(v for k, v in a.items() if k.startswith("refused_"))
    return f"{label:<10} gathered {m['gathered']:>3}  distance {m['distance_gatherers']:>8.1f}  booked {a.get('booked', '-'):>3}  refused {refused:>3}"


def main(seed: int) -> int:
    config = Path(__file__).resolve().parents[2] / "config" / "paper.toml"
    rust = hgmp.run(config=config, seed=seed, set={"allocator": "greedy"})
    python = hgmp.run(config=config, seed=seed, allocator=Greedy())
    nearest = hgmp.run(config=config, seed=seed, allocator=Nearest(limit=25.0))
    print(line("greedy", rust))
    print(line("py-greedy", python))
    print(line("nearest", nearest))
    # The same mission but for the allocator's name in the report.
    python["config"]["allocator"] = python["mission"]["allocation"]["allocator"] = "greedy"
    same = python == rust
    print("the Python greedy's report is the Rust greedy's:", "yes" if same else "NO")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 0))
