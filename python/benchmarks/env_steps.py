"""Env steps per second: HGMP's ParallelEnv on the paper's world against PettingZoo's SISL
pursuit_v6, both under the same random policy (every live agent samples its action space,
seeded), several runs each, alternated; and hgmp.run's mission time. Prints a table and a JSON
line. Run by scripts/bench-python (a release wheel); needs pettingzoo[sisl] (pygame, scipy)."""

from __future__ import annotations

import argparse
import json
import statistics
import time

import hgmp
from hgmp.env import parallel_env


def steps_per_second(make, steps: int, seed: int) -> float:
    """Steps of episodes of `make()` under the random policy until `steps` are done, per
    second of wall time (resets included, as a training loop has them)."""
    env = make()
    env.reset(seed=seed)
    for k, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + k)
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    done = 0
    t = time.perf_counter()
    while done < steps:
        if not env.agents:
            env.reset()
        env.step({a: spaces[a].sample() for a in env.agents})
        done += 1
    return done / (time.perf_counter() - t)


def mission_ms(config: str | None, runs: int) -> float:
    """Median wall milliseconds of hgmp.run for the paper's mission (seed 0)."""
    out = []
    for _ in range(runs):
        t = time.perf_counter()
        hgmp.run(config=config, seed=0)
        out.append((time.perf_counter() - t) * 1e3)
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="config/paper.toml")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--hgmp-steps", type=int, default=20000)
    ap.add_argument("--pursuit-steps", type=int, default=1000)
    ap.add_argument("--missions", type=int, default=50)
    args = ap.parse_args()
    from pettingzoo.sisl import pursuit_v6

    ours, theirs = [], []
    for r in range(args.runs):
        ours.append(steps_per_second(lambda: parallel_env(config=args.config, controlled=("hunter",)), args.hgmp_steps, r))
        theirs.append(steps_per_second(lambda: pursuit_v6.parallel_env(), args.pursuit_steps, r))
    a, b = statistics.median(ours), statistics.median(theirs)
    ms = mission_ms(args.config, args.missions)
    print(f"{'environment':<44} {'steps/s (median)':>16}  runs")
    print(f"{'hgmp paper world, 4 hunters random':<44} {a:>16,.0f}  {' '.join(f'{x:,.0f}' for x in ours)}")
    print(f"{'pursuit_v6, 8 pursuers random':<44} {b:>16,.0f}  {' '.join(f'{x:,.0f}' for x in theirs)}")
    print(f"ratio: {a / b:,.0f}x")
    print(f"hgmp.run, paper mission (seed 0): {ms:.2f} ms (median of {args.missions})")
    print(json.dumps({"hgmp_steps_per_s": a, "pursuit_steps_per_s": b, "ratio": a / b, "run_ms": ms, "hgmp_runs": ours, "pursuit_runs": theirs}))


if __name__ == "__main__":
    main()
