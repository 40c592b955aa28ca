"""One mission (``run``) or many (``sweep``), in this process or on an executor's workers."""

from __future__ import annotations

import itertools
import json
import os
from typing import Any, Iterable, Mapping, Sequence, Union

from hgmp import _hgmp

Overrides = Union[Mapping[str, Any], Sequence[str], None]
SEED_RANGE = "seeds are non-negative integers, from 0 to 9223372036854775807"


def _value(v: Any) -> str:
    """A Python value as the text of ``--set KEY=VALUE`` (read there as a TOML value)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) if not isinstance(x, str) else json.dumps(x) for x in v) + "]"
    return str(v)


def overrides(set: Overrides = None, seed: int | None = None) -> list[str]:
    """``set`` (a dict ``{"gatherer.queue": 10}`` or a list of ``"KEY=VALUE"`` texts) and the
    seed as the ``--set`` texts of the CLI, the seed last as ``--seed`` puts it."""
    if set is None:
        out = []
    elif isinstance(set, Mapping):
        out = [f"{k}={_value(v)}" for k, v in set.items()]
    elif isinstance(set, str):
        out = [set]
    else:
        out = [str(s) for s in set]
    if seed is not None:
        out.append(f"mission.seed={_seed(seed)}")
    return out


def _seed(seed: Any) -> int:
    """The seed as ``hgmp run --seed`` takes it, or ValueError with its words."""
    if isinstance(seed, bool) or not isinstance(seed, int):
        try:
            seed = int(str(seed).strip())
        except ValueError:
            raise ValueError(f"not an integer: {SEED_RANGE}") from None
    if seed < 0:
        raise ValueError(f"negative: {SEED_RANGE}")
    if seed > 2**63 - 1:
        raise ValueError(f"too large: {SEED_RANGE}")
    return seed


def fault_lines(faults: Union[str, Iterable[str], None]) -> list[str]:
    """``faults`` (one ``--fault`` line, or several) as the extension takes them."""
    if faults is None:
        return []
    if isinstance(faults, str):
        return [faults]
    return [str(f) for f in faults]


def _path(config: Any) -> str | None:
    return None if config is None else os.fspath(config)


def allocator_of(allocator: Any) -> tuple[str, Any]:
    """A Python allocator as the extension takes it: its name (its ``name`` attribute, default
    ``"python"``) and the object (an instance with a ``decide`` method, or such a class)."""
    if not callable(getattr(allocator, "decide", None)):
        raise TypeError(f"allocator: a {type(allocator).__name__} has no decide method (docs/allocators.md, 'From Python')")
    name = getattr(allocator, "name", "python")
    if not isinstance(name, str):
        raise TypeError(f"allocator: its name is a {type(name).__name__}, not a str")
    return name, allocator


def run(
    config: Any = None,
    seed: int | None = None,
    set: Overrides = None,
    faults: Union[str, Iterable[str], None] = None,
    allocator: Any = None,
) -> dict:
    """One mission in this process, as ``hgmp run --transport inproc`` runs it: ``config`` a
    TOML file (None: the paper's defaults), ``seed`` as ``--seed``, ``set`` the ``--set``
    overrides, ``faults`` the ``--fault`` lines. Returns the report as ``--json`` writes it.
    Bad input raises ValueError with the CLI's message.

    ``allocator``: a Python allocator (docs/allocators.md, "From Python"), an object with a
    ``decide(turn)`` method or such a class; the mission's ``allocator`` key becomes its name,
    and each gatherer decides by its own copy. What it raises stops the mission with
    ``hgmp.AllocatorError`` (its cause: what was raised)."""
    sets = overrides(set, seed)
    if allocator is None:
        return _hgmp.run(_path(config), sets, fault_lines(faults))
    name, obj = allocator_of(allocator)
    return _hgmp.run(_path(config), sets + [f"allocator={name}"], fault_lines(faults), (name, obj))


def _scalars(prefix: str, d: Mapping[str, Any], row: dict) -> None:
    for k, v in d.items():
        if v is None or isinstance(v, (bool, int, float, str)):
            row[prefix + k] = v


def row(report: Mapping[str, Any], seed: int, point: Mapping[str, Any]) -> dict:
    """A sweep's row for one mission: the swept values, the seed, the mission's numbers (the
    report's ``mission`` scalars) and where its tasks are (``tasks.*``)."""
    r: dict = dict(point)
    r["seed"] = seed
    r["complete"] = report["complete"]
    _scalars("", report["mission"], r)
    _scalars("tasks.", report["tasks"], r)
    return r


def _runs(seeds: Iterable[int], grid: Mapping[str, Iterable[Any]] | None):
    """Every (point, seed) of the sweep, points in the order of the grid's product."""
    keys = list(grid or {})
    values = [list(grid[k]) for k in keys]
    seeds = [_seed(s) for s in seeds]
    for combo in itertools.product(*values):
        point = dict(zip(keys, combo))
        for s in seeds:
            yield point, s


def run_chunk(
    config: str | None,
    common: list[str],
    chunk: list[tuple[dict, int]],
    threads: int,
    faults: list[str] | None = None,
    allocator: Any = None,
) -> list[dict]:
    """The rows of some of a sweep's missions (what an executor's worker runs). With a Python
    ``allocator`` they run one after the other (its ``decide`` holds the GIL)."""
    runs = [common + overrides(point, seed) for point, seed in chunk]
    faults = faults or []
    if allocator is None:
        reports = _hgmp.run_many(config, runs, threads, faults)
    else:
        name, obj = allocator_of(allocator)
        reports = [_hgmp.run(config, r + [f"allocator={name}"], faults, (name, obj)) for r in runs]
    return [row(r, seed, point) for r, (point, seed) in zip(reports, chunk)]


def sweep(
    config: Any = None,
    seeds: Iterable[int] = range(10),
    set: Overrides = None,
    grid: Mapping[str, Iterable[Any]] | None = None,
    executor: Any = None,
    chunk: int | None = None,
    threads: int | None = None,
    frame: bool | None = None,
    faults: Union[str, Iterable[str], None] = None,
    allocator: Any = None,
):
    """Missions of ``config`` with the ``set`` overrides, one for each point of ``grid`` (a dict
    of key -> values, their product) and each seed; one row per mission (see ``row``), in that
    order. Without ``executor`` they run here on ``threads`` threads (default: every core),
    ``chunk`` missions at a time; with one (any ``concurrent.futures.Executor``: a process
    pool, ``dask.distributed``, Ray), chunks of ``chunk`` missions are submitted to it, and the
    rows are the same. A pandas DataFrame when pandas is installed (``frame=False``: a list of
    dicts).

    ``faults`` (``--fault`` lines) are played in every mission with the config's, as
    ``hgmp.run`` plays them (a random target is drawn from each mission's seed). ``allocator``:
    a Python allocator as ``hgmp.run`` takes it; its missions run one after the other in each
    worker (on an executor, the allocator must be picklable: a class at a module's top level)."""
    path = _path(config)
    common = overrides(set)
    lines = fault_lines(faults)
    if allocator is not None:
        # Its type, before any mission runs (each mission checks the rest as hgmp.run does).
        allocator_of(allocator)
    runs = list(_runs(seeds, grid))
    # Every mission is checked before any runs: bad input fails here, with the CLI's message
    # (the built-in allocator the config names, when no Python one replaces it).
    _check(path, common, runs, lines, allocator is None)
    if executor is None:
        # In chunks, so that only one chunk's full reports are in memory at a time.
        n = threads or _hgmp.cores()
        size = chunk or 16 * n
        parts = [runs[i : i + size] for i in range(0, len(runs), size)]
        rows = [r for p in parts for r in run_chunk(path, common, p, n, lines, allocator)]
    else:
        size = chunk or max(1, len(runs) // (4 * _hgmp.cores()) or 1)
        parts = [runs[i : i + size] for i in range(0, len(runs), size)]
        futures = [executor.submit(run_chunk, path, common, p, threads or 1, lines, allocator) for p in parts]
        rows = [r for f in futures for r in f.result()]
    return _frame(rows, frame)


def _check(path: str | None, common: list[str], runs: list[tuple[dict, int]], faults: list[str], allocator: bool) -> None:
    seen = set()
    for point, seed in runs:
        key = tuple(sorted((k, repr(v)) for k, v in point.items()))
        if key in seen:
            continue
        seen.add(key)
        _hgmp.check(path, common + overrides(point, seed), faults, allocator)


def _frame(rows: list[dict], frame: bool | None):
    if frame is False:
        return rows
    try:
        import pandas
    except ImportError:
        if frame:
            raise
        return rows
    return pandas.DataFrame(rows)
