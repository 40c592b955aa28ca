"""``python -m hgmp.agent ROLE --mission NAME --id N [--allocator MODULE:NAME]``: this Python
process as one agent process of a multi-process mission (its world started by ``hgmp run
--mission NAME --external ROLE:N`` or ``hgmp world``). The Rust agent runtime speaks the
protocol, as ``hgmp gatherer`` does; with ``--allocator``, the gatherer decides by that Python
allocator (docs/allocators.md, "From Python") in place of the mission's gatherer-side one
(greedy, cbba or a registered one). Killed, it is lost like any agent; started again, it rejoins.

Exit codes as ``hgmp``'s: 0 the mission ended (or SIGINT/SIGTERM), 1 failed (the allocator
raised, the mission is gone), 2 bad input (a join the world refused: the agent runs in another
process already). Its log is an ``hgmp`` agent's: warnings on standard error, or with
``--log-dir DIR`` the file ``DIR/gatherer-1.log`` (info and up; ``RUST_LOG`` filters).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from typing import Any, Sequence

from hgmp import _hgmp
from hgmp.missions import allocator_of


def load(spec: str) -> Any:
    """The object ``MODULE:NAME`` names (a class, or an instance with a ``decide`` method)."""
    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise ValueError(f"--allocator {spec}: expected MODULE:NAME (e.g. mymod:Mine)")
    try:
        obj: Any = importlib.import_module(module)
    except ImportError as e:
        raise ValueError(f"--allocator {spec}: cannot import {module}: {e}") from e
    for part in name.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"--allocator {spec}: {module} has no {name}") from None
    return obj


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hgmp.agent", description=__doc__.split("\n\n")[0])
    p.add_argument("role", choices=["hunter", "gatherer", "generalist"])
    p.add_argument("--mission", required=True, help="the mission to join (its world's --mission)")
    p.add_argument("--id", required=True, type=int, help="the agent's index within its role, from 0")
    p.add_argument("--allocator", metavar="MODULE:NAME", help="a gatherer's Python allocator")
    p.add_argument(
        "--join-timeout-ms", type=int, default=20000, metavar="MS", help="how long to wait for the world to create the mission"
    )
    p.add_argument(
        "--log-dir",
        metavar="DIR",
        help="write the log to DIR/ROLE-ID.log (info; RUST_LOG filters), as hgmp's agents do; without it, warnings on standard error",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        # `python -m` puts the working directory on the path: MODULE may be a file there.
        allocator = None if args.allocator is None else allocator_of(load(args.allocator))
        if args.id < 0 or args.join_timeout_ms < 0:
            raise ValueError("--id and --join-timeout-ms are whole numbers, 0 or more")
        if args.log_dir is not None:
            try:
                os.makedirs(args.log_dir, exist_ok=True)
            except OSError as e:
                raise ValueError(f"--log-dir {args.log_dir}: {e.strerror}") from e
        how = _hgmp.agent(args.role, args.mission, args.id, args.join_timeout_ms, allocator, args.log_dir)
    except (ValueError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except _hgmp.AllocatorError:
        # Its traceback: where in the allocator it failed (its cause).
        traceback.print_exc()
        return 1
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if how == "terminated":
        print(f"{args.role}:{args.id}: stopped by a signal", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
