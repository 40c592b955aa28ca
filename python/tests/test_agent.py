"""`python -m hgmp.agent`: a Python gatherer process joins a mission that `hgmp run --external`
started without it. With the Python greedy, the mission is `hgmp run --set allocator=greedy`
in-process, byte for byte; an allocator that raises makes the process leave (the mission goes
on without it, degraded); bad arguments are refused."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from conftest import REPO

EXAMPLES = REPO / "examples" / "python"


class External:
    """A mission of its own (a short runtime directory: iceoryx2's socket paths must fit 107
    bytes) run by `hgmp run --external`, with agent processes started by hand."""

    def __init__(self, exe: Path, name: str):
        self.exe, self.name = exe, f"{name}-{os.getpid()}"
        self.dir = Path(tempfile.mkdtemp(prefix="hgmp-py-"))
        self.env = {**os.environ, "HGMP_RUNTIME_DIR": str(self.dir / "rt"), "PYTHONPATH": os.pathsep.join([str(EXAMPLES), str(REPO / "python" / "tests")])}

    def run(self, external: str, *args: str) -> subprocess.Popen:
        cmd = [str(self.exe), "run", "-q", "--mission", self.name, "--external", external, *args]
        return subprocess.Popen(cmd, cwd=REPO, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def agent(self, *args: str) -> subprocess.Popen:
        cmd = [sys.executable, "-m", "hgmp.agent", *args, "--mission", self.name]
        return subprocess.Popen(cmd, cwd=REPO, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def leftovers(self) -> list:
        """What of the mission is still on the machine: files in its runtime directory, shared
        memory with its prefix (`hgmp_shm::MissionEnv`: FNV-1a of the name)."""
        rt = self.dir / "rt"
        left = sorted(os.listdir(rt)) if rt.exists() else []
        h = 0xCBF29CE484222325
        for b in self.name.encode():
            h = ((h ^ b) * 0x100000001B3) & (2**64 - 1)
        prefix = f"hgmp_{h & 0xFFFFFFFFFFFF:012x}_"
        return left + sorted(n for n in os.listdir("/dev/shm") if n.startswith(prefix))

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def external(hgmp_cli, request):
    e = External(hgmp_cli, "py" + str(abs(hash(request.node.name)) % 10**6))
    yield e
    e.close()


def finish(p: subprocess.Popen, timeout: float = 240) -> tuple[int, str]:
    try:
        _, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
        pytest.fail(f"killed after {timeout} s: {err}")
    return p.returncode, err


@pytest.mark.parametrize("seed", [0, 1])
def test_a_python_gatherer_process_gives_the_in_process_mission(cli, external, seed):
    j, d, t = (external.dir / f"ext.{ext}" for ext in ("json", "digests", "timings.json"))
    args = ["--set", "allocator=greedy", "--seed", str(seed)]
    run = external.run("gatherer:1", *args, "--json", str(j), "--digests", str(d), "--timings", str(t))
    agent = external.agent("gatherer", "--id", "1", "--allocator", "greedy:Greedy")
    code, err = finish(run)
    assert code == 0, err
    code, aerr = finish(agent)
    assert code == 0, aerr
    ji, di = external.dir / "in.json", external.dir / "in.digests"
    p = cli.run("run", "-q", "--transport", "inproc", *args, "--json", str(ji), "--digests", str(di))
    assert p.returncode == 0, p.stderr
    assert d.read_bytes() == di.read_bytes()
    assert j.read_bytes() == ji.read_bytes()
    assert json.loads(j.read_text())["mission"]["allocation"]["allocator"] == "greedy"
    # Timed as any agent: every one of the 6 agents' books has each tick's observation.
    timings = json.loads(t.read_text())
    observations = next(m for m in timings["messages"] if m["name"] == "observation")
    assert observations["count"] == 6 * timings["ticks"]
    assert external.leftovers() == []


def test_a_raising_allocator_makes_the_process_leave(external):
    j = external.dir / "ext.json"
    run = external.run("gatherer:0", "--set", "allocator=greedy", "--seed", "3", "--json", str(j))
    agent = external.agent("gatherer", "--id", "0", "--allocator", "raising:Raising")
    code, aerr = finish(agent)
    assert code == 1, aerr
    assert 'hgmp.AllocatorError: allocator "python": Raising.decide failed for gatherer 0 at tick 20' in aerr, aerr
    assert "ZeroDivisionError" in aerr and "raising.py" in aerr, aerr
    code, err = finish(run)
    # The mission ran to its end without it: complete, degraded (exit code 3), no task lost.
    assert code == 3, err
    report = json.loads(j.read_text())
    assert report["complete"] and report["mission"]["agents_lost"] == 1 and report["tasks"]["lost"] == 0
    assert any(line.startswith("gatherer:0 lost in tick 2") for line in report["degraded"]), report["degraded"]
    assert external.leftovers() == []


@pytest.mark.parametrize(
    "args, says",
    [
        (["gatherer", "--id", "1", "--allocator", "greedy"], "--allocator greedy: expected MODULE:NAME"),
        (["gatherer", "--id", "1", "--allocator", "no_such_module:X"], "cannot import no_such_module"),
        (["gatherer", "--id", "1", "--allocator", "greedy:Nope"], "greedy has no Nope"),
        (["gatherer", "--id", "1", "--allocator", "json:dumps"], "allocator: a function has no decide method"),
        (["hunter", "--id", "1", "--allocator", "greedy:Greedy"], "hunter:1: --allocator is a gatherer's"),
    ],
)
def test_bad_arguments_are_refused(external, args, says):
    code, err = finish(external.agent(*args), timeout=60)
    assert code == 2, err
    assert err.startswith("error: ") and says in err, err


def test_a_mission_whose_gatherers_have_no_allocator_to_replace(external):
    run = external.run("gatherer:1", "--set", "runtime.join_timeout_ms=3000")
    code, aerr = finish(external.agent("gatherer", "--id", "1", "--allocator", "greedy:Greedy"))
    assert code == 1, aerr
    assert 'the mission\'s allocator "hunter-gatherer" has no gatherer-side one' in aerr, aerr
    code, err = finish(run)
    assert code == 1 and "missing: gatherer:1" in err, err
    assert external.leftovers() == []


def test_a_second_process_for_the_same_agent_is_refused_with_exit_code_2(external):
    """Two Python processes for gatherer:1: the world takes the first JOIN and refuses the other
    (bad input, exit code 2, as ``hgmp gatherer``); the mission runs with the one it took. The
    one it took logs to --log-dir."""
    j, logs = external.dir / "ext.json", external.dir / "logs"
    run = external.run("gatherer:1", "--set", "allocator=greedy", "--seed", "2", "--json", str(j))
    first = external.agent("gatherer", "--id", "1", "--allocator", "greedy:Greedy", "--log-dir", str(logs))
    second = external.agent("gatherer", "--id", "1", "--allocator", "greedy:Greedy", "--log-dir", str(logs))
    (c1, e1), (c2, e2) = finish(first), finish(second)
    assert sorted([c1, c2]) == [0, 2], (c1, e1, c2, e2)
    refused = e1 if c1 == 2 else e2
    assert refused.startswith("error: gatherer:1: ") and "running in another process already" in refused, refused
    code, err = finish(run)
    report = json.loads(j.read_text())
    assert report["complete"] and report["tasks"]["lost"] == 0, report
    # A JOIN refused while the agents join changes nothing; one refused later is named (exit 3).
    assert (code == 3) == bool(report["degraded"]) and code in (0, 3), (code, err)
    assert all("from a second process for gatherer:1" in d for d in report["degraded"]), report["degraded"]
    log = (logs / "gatherer-1.log").read_text()
    assert 'hgmp{process="gatherer-1"}: joined mission' in log and "mission finished" in log, log
    assert external.leftovers() == []
