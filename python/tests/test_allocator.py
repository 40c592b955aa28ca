"""Python allocators (docs/allocators.md, "From Python"): a Python greedy gives the Rust greedy's
missions byte for byte, in `hgmp.run` and the env; what an allocator raises, or a decision that
is not one, stops the mission with `hgmp.AllocatorError` naming the method."""

from __future__ import annotations

import json
import sys

import pytest

import hgmp
from conftest import REPO

sys.path.insert(0, str(REPO / "examples" / "python"))
from greedy import Greedy  # noqa: E402


def as_greedy(report: dict) -> dict:
    """The report with the Python allocator's name (in the config and the allocation's counts)
    replaced by `greedy`."""
    assert report["config"]["allocator"] == report["mission"]["allocation"]["allocator"] == Greedy.name
    mission = {**report["mission"], "allocation": {**report["mission"]["allocation"], "allocator": "greedy"}}
    return {**report, "config": {**report["config"], "allocator": "greedy"}, "mission": mission}


def text(report: dict) -> str:
    return json.dumps(report, indent=2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_python_greedy_is_the_rust_greedy(cli, repo, seed):
    paper = repo / "config" / "paper.toml"
    expected = cli.report("--config", str(paper), "--seed", str(seed), "--set", "allocator=greedy")
    got = hgmp.run(config=paper, seed=seed, allocator=Greedy())
    # The same bytes of `--json` content, in the same order, with the same types.
    assert text(as_greedy(got)) == text(expected)
    assert expected["mission"]["gathered"] > 0 and expected["mission"]["allocation"]["refused_taken"] > 0


def test_with_faults_the_python_greedy_is_the_rust_greedy(cli, repo):
    """A Python allocator's mission plays the fault plan as the CLI plays it: kills within a
    tick, a stop, restarts (the chaos scenario), and a line of its own."""
    chaos = repo / "config" / "scenarios" / "chaos.toml"
    fault = "kill gatherer:0 at=120 phase=negotiate"
    expected = cli.report("--config", str(chaos), "--seed", "2", "--set", "allocator=greedy", "--fault", fault)
    got = hgmp.run(config=chaos, seed=2, allocator=Greedy(), faults=fault)
    assert text(as_greedy(got)) == text(expected)
    assert expected["faults"]["injected"] > 3 and expected["faults"]["recovered"] > 0


def test_a_class_is_an_allocator_too_and_each_gatherer_has_its_own():
    class Counting(Greedy):
        name = "counting"

        def __init__(self):
            self.seen = set()

        def decide(self, turn):
            self.seen.add(turn["gatherer"])
            assert self.seen == {turn["gatherer"]}, "two gatherers share an object"
            return super().decide(turn)

    sets = {"mission.iterations": 200, "agents.gatherers": 3}
    by_class = hgmp.run(seed=5, set=sets, allocator=Counting)
    instance = Counting()
    by_instance = hgmp.run(seed=5, set=sets, allocator=instance)
    assert by_class == by_instance and instance.seen == set()
    assert by_class["config"]["allocator"] == "counting"


def test_start_gets_the_setup():
    setups = []

    class Starting(Greedy):
        def start(self, setup):
            setups.append(setup)

    hgmp.run(seed=9, set={"mission.iterations": 5, "agents.gatherers": 2, "gatherer.queue": 4}, allocator=Starting)
    assert setups == [
        {"gatherer": g, "gatherers": 2, "hunters": setups[0]["hunters"], "queue": 4, "seed": 9} for g in (0, 1)
    ]


class Raising(Greedy):
    def decide(self, turn):
        if turn["tick"] == 7 and turn["gatherer"] == 1:
            return 1 / 0
        return super().decide(turn)


def test_a_raising_allocator_stops_the_mission_naming_it():
    with pytest.raises(hgmp.AllocatorError) as e:
        hgmp.run(seed=1, allocator=Raising())
    assert str(e.value) == 'allocator "py-greedy": Raising.decide failed for gatherer 1 at tick 7'
    assert isinstance(e.value.__cause__, ZeroDivisionError)


@pytest.mark.parametrize(
    "answer, says",
    [
        ("claim", "decide returned a str, not a dict (or None)"),
        ({"claims": None}, "decide returned the decision with the key \"claims\" (its keys: claim, messages)"),
        ({"claim": {"hunter": 0, "task": -1, "share": 0.5}}, "decide returned a claim whose \"task\" is not one"),
        ({"claim": {"hunter": 0, "task": 1}}, "decide returned a claim without \"share\""),
        ({"messages": [{"to": None, "entries": [{"task": 1}]}]}, "decide returned an entry without \"agent\""),
    ],
)
def test_a_decision_that_is_not_one_stops_the_mission(answer, says):
    class Bad:
        name = "bad"

        def decide(self, turn):
            return answer

    with pytest.raises(hgmp.AllocatorError, match="^allocator \"bad\": Bad.decide failed for gatherer 0 at tick 0$") as e:
        hgmp.run(seed=1, allocator=Bad())
    assert isinstance(e.value.__cause__, TypeError)
    assert str(e.value.__cause__).startswith(says), str(e.value.__cause__)


def test_a_raising_start_and_a_bad_object_or_name():
    class Failing(Greedy):
        def start(self, setup):
            raise KeyError("nope")

    with pytest.raises(hgmp.AllocatorError, match="^allocator \"py-greedy\": Failing.start failed for gatherer 0$") as e:
        hgmp.run(seed=1, allocator=Failing())
    assert isinstance(e.value.__cause__, KeyError)
    # A class: its name, also when calling it fails.
    with pytest.raises(hgmp.AllocatorError, match="^allocator \"py-greedy\": Failing.start failed for gatherer 0$"):
        hgmp.run(seed=1, allocator=Failing)

    class Unbuildable(Greedy):
        def __init__(self, needed):
            pass

    with pytest.raises(hgmp.AllocatorError, match=r"^allocator \"py-greedy\": Unbuildable\(\) failed for gatherer 0$") as e:
        hgmp.run(seed=1, allocator=Unbuildable)
    assert isinstance(e.value.__cause__, TypeError)
    with pytest.raises(TypeError, match="has no decide method"):
        hgmp.run(allocator=object())
    for name, says in [
        ("greedy", 'allocator: cannot register an allocator named "greedy": it is built in'),
        ("No Way", 'override `allocator=No Way`: `allocator` = "No Way" is out of range'),
    ]:

        class Named(Greedy):
            pass

        Named.name = name
        with pytest.raises(ValueError) as e:
            hgmp.run(allocator=Named())
        assert str(e.value).startswith(says), str(e.value)


def test_the_env_takes_a_python_allocator(cli):
    pytest.importorskip("pettingzoo")
    from hgmp.env import DEFAULT, parallel_env

    sets = {"mission.iterations": 400}
    expected = cli.report("--seed", "3", "--set", "allocator=greedy", "--set", "mission.iterations=400")
    env = parallel_env(controlled=("hunter",), set=sets, allocator=Greedy())
    env.reset(seed=3)
    while env.agents:
        env.step({a: DEFAULT for a in env.agents})
    assert text(as_greedy(env.report())) == text(expected)
    env = parallel_env(controlled=("hunter",), set=sets, allocator=Raising())
    env.reset(seed=3)
    with pytest.raises(hgmp.AllocatorError, match="Raising.decide failed for gatherer 1 at tick 7"):
        while env.agents:
            env.step({a: DEFAULT for a in env.agents})
