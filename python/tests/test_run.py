"""`hgmp.run`: the report of `hgmp run --transport inproc --json`, bad input as the CLI says it,
and the GIL released while a mission runs."""

from __future__ import annotations

import threading

import pytest

import hgmp


@pytest.mark.parametrize(
    "config, seed, sets",
    [
        ("config/paper.toml", 7, {"gatherer.queue": 10}),
        ("config/single-type.toml", 3, {"mission.iterations": 300}),
        ("config/obstacles.toml", 1, {"mission.iterations": 300, "hunter.patience": 20}),
        (None, 0, {"comms.loss": 0.1, "comms.latency_to_hunter": 2, "mission.iterations": 300}),
    ],
)
def test_run_is_the_cli_report(cli, repo, config, seed, sets):
    path = None if config is None else repo / config
    args = [] if path is None else ["--config", str(path)]
    args += ["--seed", str(seed)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    expected = cli.report(*args)
    got = hgmp.run(config=path, seed=seed, set=sets)
    assert got == expected
    # In the order of the JSON's fields, too.
    assert list(got) == list(expected) and list(got["mission"]) == list(expected["mission"])
    assert [type(v) for v in got["mission"].values()] == [type(v) for v in expected["mission"].values()]
    assert got["complete"] and got["tasks"]["lost"] == 0


@pytest.mark.parametrize("allocator", ["hunter-gatherer", "greedy", "ssi", "cbba", "central"])
def test_every_built_in_allocator_is_the_cli_report(cli, allocator):
    sets = {"allocator": allocator, "mission.iterations": 300}
    expected = cli.report("--seed", "4", *[a for k, v in sets.items() for a in ("--set", f"{k}={v}")])
    got = hgmp.run(seed=4, set=sets)
    assert got == expected
    # The default is left out of the config, as the CLI leaves it out.
    assert got["config"].get("allocator", "hunter-gatherer") == allocator


def test_overrides_as_texts_are_the_same_as_a_dict():
    a = hgmp.run(set={"mission.iterations": 200, "gatherer.ordering": "greedy"}, seed=2)
    b = hgmp.run(set=["mission.iterations=200", "gatherer.ordering=greedy", "mission.seed=2"])
    assert a == b


BAD = [
    # (CLI arguments after `run --transport inproc`, hgmp.run keywords)
    (["--set", "gatherer.queu=10"], {"set": {"gatherer.queu": 10}}),
    (["--set", "gatherer.queue=-3"], {"set": {"gatherer.queue": -3}}),
    (["--set", "grid.connectivity=6"], {"set": {"grid.connectivity": 6}}),
    (["--set", "gatherer.ordering=best"], {"set": {"gatherer.ordering": "best"}}),
    (["--set", "nonsense"], {"set": ["nonsense"]}),
    (["--config", "no/such/file.toml"], {"config": "no/such/file.toml"}),
    (["--set", "tasks.count=20000"], {"set": {"tasks.count": 20000}}),
    # Only a built world can tell.
    (["--set", "grid.obstacles=0.5", "--set", "tasks.count=4990"], {"set": {"grid.obstacles": 0.5, "tasks.count": 4990}}),
    # A user's allocator that this executable did not register; a name no allocator can have.
    (["--set", "allocator=price-claims"], {"set": {"allocator": "price-claims"}}),
    (["--set", "allocator=no way"], {"set": {"allocator": "no way"}}),
    (["--fault", "kill hunter:9 at=10"], {"faults": ["kill hunter:9 at=10"]}),
    (["--fault", "explode hunter:0"], {"faults": "explode hunter:0"}),
    (["--fault", "kill gatherer:1 at=2000"], {"faults": ["kill gatherer:1 at=2000"]}),
]


@pytest.mark.parametrize("args, kwargs", BAD)
def test_bad_input_raises_value_error_with_the_cli_message(cli, args, kwargs):
    expected = cli.error("run", "--transport", "inproc", "--quiet", *args)
    with pytest.raises(ValueError) as e:
        hgmp.run(**kwargs)
    assert str(e.value) == expected


def test_a_faulted_mission_is_the_cli_report(cli):
    faults = ["kill gatherer:1 at=200", "kill random every=150"]
    args = [a for f in faults for a in ("--fault", f)]
    expected = cli.report("--seed", "3", *args)
    assert hgmp.run(seed=3, faults=faults) == expected
    assert expected["faults"] != hgmp.run(seed=3)["faults"]


def test_bad_faults_of_a_sweep_are_the_cli_message(cli):
    expected = cli.error("run", "--transport", "inproc", "--quiet", "--fault", "kill hunter:9 at=10")
    with pytest.raises(ValueError) as e:
        hgmp.sweep(seeds=[0, 1], faults="kill hunter:9 at=10")
    assert str(e.value) == expected


@pytest.mark.parametrize("seed, words", [(-1, "negative"), (2**63, "too large"), ("x", "not an integer")])
def test_bad_seeds_say_what_the_cli_says(cli, seed, words):
    p = cli.run("run", "--transport", "inproc", "--seed", str(seed))
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        hgmp.run(seed=seed)
    assert str(e.value).startswith(words)
    assert str(e.value) in p.stderr


def test_the_gil_is_released_while_a_mission_runs():
    """While one thread is inside hgmp.run, another runs Python code: with the GIL held, the
    main thread could not take a step until the mission returned."""
    entered, done = threading.Event(), threading.Event()

    def work():
        entered.set()
        hgmp.run(set={"mission.iterations": 4000})
        done.set()

    t = threading.Thread(target=work)
    t.start()
    entered.wait()
    steps = 0
    while not done.is_set():
        steps += 1
    t.join()
    # Millions with the GIL released; with it held, only what runs between the mission's end
    # and `done.set()`.
    assert steps > 100_000, steps
