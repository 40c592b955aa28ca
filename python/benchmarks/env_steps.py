"""Env steps per second: HGMP's ParallelEnv on the paper's world against PettingZoo's SISL
pursuit_v6, both under the same random policy (every live agent samples its action space,
seeded), several runs each, alternated; and hgmp.run's mission time. Prints a table and a JSON
line. Run by scripts/bench-python (a release wheel); needs pettingzoo[sisl] (pygame, scipy)."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time

import hgmp
from hgmp.env import parallel_env


def steps_per_second(make, steps: int, seed: int) -> tuple[float, float]:
    """Steps of episodes of `make()` under the random policy until `steps` are done, per
    second of wall time and per second of this process's CPU time (resets included, as a
    training loop has them). The policy, the same for both environments: every live agent
    samples its action space (`action_space(agent).sample()`, seeded), as PettingZoo's
    examples do."""
    env = make()
    env.reset(seed=seed)
    for k, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed * 1000 + k)
    done = 0
    wall, cpu = time.perf_counter(), time.process_time()
    while done < steps:
        if not env.agents:
            env.reset()
        env.step({a: env.action_space(a).sample() for a in env.agents})
        done += 1
    return done / (time.perf_counter() - wall), done / (time.process_time() - cpu)


def mission_ms(config: str, runs: int, cli: str | None) -> dict:
    """Medians of hgmp.run's wall milliseconds for the mission (seed 0), the whole call (config
    read, mission, report to Python objects), and, alternated with it in the same sitting, the
    CLI's in-process mission time: the sum of its ticks (`--timings`)."""
    ours, theirs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        t_json = os.path.join(tmp, "t.json")
        for _ in range(runs):
            t = time.perf_counter()
            hgmp.run(config=config, seed=0)
            ours.append((time.perf_counter() - t) * 1e3)
            if cli:
                args = [cli, "run", config, "--transport", "inproc", "--quiet", "--seed", "0", "--timings", t_json]
                subprocess.run(args, check=True)
                tick = json.load(open(t_json))["tick"]
                theirs.append(tick["mean_us"] * tick["count"] / 1e3)
    # As `cargo bench -p hgmp-engine --bench missions -- quick paper` times the engine: a pass
    # over seeds 0-19, per mission, the median of 3 passes.
    passes = []
    for _ in range(3):
        t = time.perf_counter()
        for seed in range(20):
            hgmp.run(config=config, seed=seed)
        passes.append((time.perf_counter() - t) * 1e3 / 20)
    out = {"run_ms": statistics.median(ours), "run_seeds_ms": statistics.median(passes)}
    if theirs:
        out["cli_ticks_ms"] = statistics.median(theirs)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="config/paper.toml")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--hgmp-steps", type=int, default=20000)
    ap.add_argument("--pursuit-steps", type=int, default=1000)
    ap.add_argument("--missions", type=int, default=30)
    ap.add_argument("--cli", help="the release hgmp binary, for the CLI's mission time")
    args = ap.parse_args()
    from pettingzoo.sisl import pursuit_v6

    ours, theirs = [], []
    for r in range(args.runs):
        ours.append(steps_per_second(lambda: parallel_env(config=args.config, controlled=("hunter",)), args.hgmp_steps, r))
        theirs.append(steps_per_second(lambda: pursuit_v6.parallel_env(), args.pursuit_steps, r))
    med = lambda xs, k: statistics.median(x[k] for x in xs)  # noqa: E731
    a, b = med(ours, 0), med(theirs, 0)
    ac, bc = med(ours, 1), med(theirs, 1)
    ms = mission_ms(args.config, args.missions, args.cli)
    print(f"{'environment':<36} {'steps/s wall':>13} {'steps/s CPU':>12}  runs (wall)")
    print(f"{'hgmp paper world, 4 hunters':<36} {a:>13,.0f} {ac:>12,.0f}  {' '.join(f'{x[0]:,.0f}' for x in ours)}")
    print(f"{'pursuit_v6, 8 pursuers':<36} {b:>13,.0f} {bc:>12,.0f}  {' '.join(f'{x[0]:,.0f}' for x in theirs)}")
    print(f"ratio: {a / b:,.0f}x wall, {ac / bc:,.0f}x CPU")
    print(f"hgmp.run, the mission (seed 0): {ms['run_ms']:.2f} ms (median of {args.missions}, wall)")
    if "cli_ticks_ms" in ms:
        c = ms["cli_ticks_ms"]
        print(f"hgmp run --transport inproc, its ticks: {c:.2f} ms (alternated; hgmp.run / CLI = {ms['run_ms'] / c:.2f})")
    print(f"hgmp.run, seeds 0-19: {ms['run_seeds_ms']:.2f} ms per mission (median of 3 passes)")
    print(json.dumps({"hgmp": ours, "pursuit": theirs, "ratio_wall": a / b, "ratio_cpu": ac / bc, **ms}))


if __name__ == "__main__":
    main()
