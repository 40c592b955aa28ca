"""`hgmp.sweep`: one row per mission, each the numbers of `hgmp.run`'s report; the same rows on a
local process pool as in this process; bad input refused before anything runs."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import pytest

import hgmp
from hgmp.missions import row

SETS = {"mission.iterations": 200}
GRID = {"gatherer.queue": [1, 4], "hunter.alpha": [0.2, 0.35]}


def test_rows_are_the_reports_of_each_mission():
    rows = hgmp.sweep(seeds=range(3), set=SETS, grid=GRID, frame=False)
    assert len(rows) == 2 * 2 * 3
    k = 0
    for q in GRID["gatherer.queue"]:
        for a in GRID["hunter.alpha"]:
            for seed in range(3):
                r = rows[k]
                k += 1
                assert (r["gatherer.queue"], r["hunter.alpha"], r["seed"]) == (q, a, seed)
                report = hgmp.run(seed=seed, set={**SETS, "gatherer.queue": q, "hunter.alpha": a})
                assert r == row(report, seed, {"gatherer.queue": q, "hunter.alpha": a})
                assert r["ticks"] == 200 and r["tasks.lost"] == 0
    # Different missions: not every row the same.
    assert len({r["eta_t"] for r in rows}) > 1


def test_an_executor_gives_the_same_rows():
    local = hgmp.sweep(seeds=range(4), set=SETS, grid=GRID, frame=False)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        spread = hgmp.sweep(seeds=range(4), set=SETS, grid=GRID, executor=pool, chunk=3, frame=False)
    assert spread == local


def test_a_grid_over_allocators():
    names = ["hunter-gatherer", "greedy", "ssi", "cbba", "central"]
    rows = hgmp.sweep(seeds=[1], set=SETS, grid={"allocator": names}, frame=False)
    assert [r["allocator"] for r in rows] == names
    for r in rows:
        report = hgmp.run(seed=1, set={**SETS, "allocator": r["allocator"]})
        assert r == row(report, 1, {"allocator": r["allocator"]})
    assert len({r["eta_t"] for r in rows}) > 1


def test_a_data_frame_when_pandas_is_there():
    pandas = pytest.importorskip("pandas")
    df = hgmp.sweep(seeds=[5, 6], set=SETS)
    assert isinstance(df, pandas.DataFrame)
    assert list(df["seed"]) == [5, 6]
    assert df.loc[0, "gathered"] == hgmp.run(seed=5, set=SETS)["mission"]["gathered"]


def test_bad_input_is_refused_before_any_mission_runs(cli):
    expected = cli.error("run", "--transport", "inproc", "--set", "gatherer.queue=0")
    with pytest.raises(ValueError) as e:
        hgmp.sweep(seeds=range(2), grid={"gatherer.queue": [4, 0]}, set=SETS)
    assert str(e.value) == expected

    class Refuses:
        def submit(self, *args, **kwargs):
            raise AssertionError("a mission was submitted")

    with pytest.raises(ValueError):
        hgmp.sweep(seeds=range(2), grid={"gatherer.queue": [0]}, executor=Refuses())


def test_faults_are_played_in_every_mission_as_run_plays_them(repo):
    """The config's [[faults]] and [restart] and the ``faults`` lines: each row is the numbers of
    ``hgmp.run``'s report of that mission (a random target drawn from each one's seed)."""
    chaos = repo / "config/scenarios/chaos.toml"
    lines = ["kill random every=90", "stop gatherer:0 at=150 duration=20"]
    sets = {"mission.iterations": 300}
    rows = hgmp.sweep(config=chaos, seeds=range(3), set=sets, faults=lines, frame=False)
    for seed, r in enumerate(rows):
        report = hgmp.run(config=chaos, seed=seed, set=sets, faults=lines)
        assert r == row(report, seed, {})
        assert report["faults"]["injected"] > 3 and r["tasks.lost"] == 0
    # Not the missions without the lines, nor one mission three times.
    assert rows[0] != row(hgmp.run(config=chaos, seed=0, set=sets), 0, {})
    assert len({r["gathered"] for r in rows} | {r["eta_t"] for r in rows}) > 1


def test_a_python_allocator_sweeps_as_run_runs_it(repo):
    import sys

    sys.path.insert(0, str(repo / "examples" / "python"))
    from greedy import Greedy

    rows = hgmp.sweep(seeds=range(2), set=SETS, grid={"gatherer.queue": [2, 4]}, allocator=Greedy, faults="kill gatherer:1 at=60", frame=False)
    k = 0
    for q in (2, 4):
        for seed in range(2):
            report = hgmp.run(seed=seed, set={**SETS, "gatherer.queue": q}, allocator=Greedy(), faults="kill gatherer:1 at=60")
            assert rows[k] == row(report, seed, {"gatherer.queue": q})
            assert report["config"]["allocator"] == Greedy.name
            k += 1
