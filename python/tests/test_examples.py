"""examples/python/: the allocator example runs and says what it shows (the Python greedy's
report is the Rust greedy's, a detour limit gathers fewer tasks)."""

from __future__ import annotations

import subprocess
import sys

from conftest import REPO


def test_allocate_example():
    p = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "allocate.py"), "1"],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert [l.split()[0] for l in lines[:3]] == ["greedy", "py-greedy", "nearest"]
    assert lines[0].split()[1:] == lines[1].split()[1:]
    gathered = [int(l.split()[2]) for l in lines[:3]]
    assert 0 < gathered[2] < gathered[0]
    assert lines[3] == "the Python greedy's report is the Rust greedy's: yes"
