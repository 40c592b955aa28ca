"""A PettingZoo ``ParallelEnv`` over an HGMP mission: the controlled agents' moves come from the
actions, every other agent follows the scheme; sensing, announcing and negotiating stay the
model's rules, so a learned exploration policy still trades its tasks by the paper.

- Agents: the controlled ones (``controlled=("hunter",)``: roles or names), named as the
  mission names them (``hunter_0``, ``gatherer_1``, ...), in the mission's order.
- Actions: ``Discrete(2 + moves)``: ``DEFAULT`` (0, the scheme's own step for this tick),
  ``STAY`` (1), or 2 + a direction of ``MOVES`` (north, east, south, west, then the diagonals on
  an 8-neighbour grid). A move off the grid, into a wall, or by a hunter that holds a task
  leaves the agent where it is.
- Observations: a dict of NumPy arrays: ``tile`` (x, y); ``window``, the team's known map in a
  ``window`` x ``window`` square around the agent (``UNKNOWN``, ``FREE``, ``BLOCKED``, ``TASK``:
  a task the team knows of), rows from north to south; ``state`` (holding a task 0/1, tasks in
  its plan); ``board`` (tick, tasks on the board, ticks the oldest has waited). The arrays are
  views of the environment's buffer, rewritten at every step: copy them to keep them.
- Reward: the incentive the agent earned this tick minus its distance moved times its role's
  rho (SPEC section 9). An agent lost to a fault (``faults=``, or the config's ``[[faults]]``)
  is terminated and leaves ``agents`` (also when its ``[restart]`` rule brings a fresh one back
  at once); restarted, it is played by the
  scheme from then on and does not come back into ``agents``. Every agent is truncated at the
  mission's last tick.

``env.report()`` is the mission's report as ``hgmp run --json`` writes it; with every action
``DEFAULT`` it is ``hgmp run --transport inproc``'s for the same config and seed.
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Union

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from hgmp import _hgmp
from hgmp.missions import allocator_of, fault_lines, overrides

DEFAULT = _hgmp.DEFAULT
STAY = _hgmp.STAY
UNKNOWN, FREE, BLOCKED, TASK = _hgmp.UNKNOWN, _hgmp.FREE, _hgmp.BLOCKED, _hgmp.TASK
#: (dx, dy) of the moves 2, 3, ...: north, east, south, west, north-east, south-east,
#: south-west, north-west (y grows southward; the diagonals only on an 8-neighbour grid).
MOVES = tuple(tuple(d) for d in _hgmp.DIRECTIONS)


def parallel_env(
    config: Any = None,
    controlled: Iterable[str] = ("hunter",),
    seed: int | None = None,
    set: Any = None,
    window: int = 11,
    render_mode: str | None = None,
    allocator: Any = None,
    faults: Union[str, Iterable[str], None] = None,
) -> "HgmpParallelEnv":
    """The environment of the mission in ``config`` (None: the paper's defaults) with the
    ``set`` overrides and ``seed``; ``controlled`` names the acting agents by role or name.
    ``allocator``: the gatherers' Python allocator, as ``hgmp.run`` takes it; ``faults``: the
    ``--fault`` lines, played with the config's ``[[faults]]`` and ``[restart]`` as ``hgmp.run``
    plays them."""
    return HgmpParallelEnv(config, controlled, seed, set, window, render_mode, allocator, faults)


class HgmpParallelEnv(ParallelEnv):
    metadata = {"name": "hgmp_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, config=None, controlled=("hunter",), seed=None, set=None, window=11, render_mode=None, allocator=None, faults=None):
        if isinstance(controlled, str):
            controlled = (controlled,)
        path = None if config is None else os.fspath(config)
        sets = overrides(set, seed)
        lines = fault_lines(faults)
        if allocator is None:
            self._core = _hgmp.EnvCore(path, sets, list(controlled), int(window), None, lines)
        else:
            name, obj = allocator_of(allocator)
            self._core = _hgmp.EnvCore(path, sets + [f"allocator={name}"], list(controlled), int(window), (name, obj), lines)
        self.render_mode = render_mode
        names = self._core.agent_names()
        slots = self._core.controlled()
        self.possible_agents = [names[k] for k in slots]
        self.agents: list[str] = []
        width, height, k, moves, iterations, plan_max, board_max, size = self._core.layout()
        self.max_cycles = iterations
        n = len(slots)
        self._raw = np.zeros(size, np.uint8)
        frame = self._raw.view(
            np.dtype(
                [
                    ("reward", "<f8", (n,)),
                    ("tile", "<i4", (n, 2)),
                    ("state", "<i4", (n, 2)),
                    ("board", "<i4", (3,)),
                    ("alive", "u1", (n,)),
                    ("done", "u1"),
                    ("window", "i1", (n, k, k)),
                ]
            )
        )
        self._reward = frame["reward"][0]
        self._alive = frame["alive"][0]
        self._done = frame["done"][0:1]
        tiles, states, board, windows = frame["tile"][0], frame["state"][0], frame["board"][0], frame["window"][0]
        self._obs = {
            a: {"tile": tiles[i], "window": windows[i], "state": states[i], "board": board}
            for i, a in enumerate(self.possible_agents)
        }
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._infos = {a: {} for a in self.possible_agents}
        obs_space = spaces.Dict(
            {
                "tile": spaces.Box(0, max(width, height) - 1, (2,), np.int32),
                "window": spaces.Box(UNKNOWN, TASK, (k, k), np.int8),
                "state": spaces.Box(0, np.array([1, plan_max], np.int32), (2,), np.int32),
                "board": spaces.Box(0, np.array([iterations, board_max, iterations], np.int32), (3,), np.int32),
            }
        )
        self._obs_spaces = {a: obs_space for a in self.possible_agents}
        self._act_spaces = {a: spaces.Discrete(2 + moves) for a in self.possible_agents}
        # Actions for every possible agent, DEFAULT for those not given one.
        self._actions = bytearray(n)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_spaces[agent]

    def _load(self, frame: bytes) -> None:
        self._raw[:] = np.frombuffer(frame, np.uint8)

    def reset(self, seed: int | None = None, options: dict | None = None):
        self._load(self._core.reset(None if seed is None else int(seed)))
        self.agents = [a for a in self.possible_agents if self._alive[self._index[a]]]
        return {a: self._obs[a] for a in self.agents}, {a: self._infos[a] for a in self.agents}

    def step(self, actions: dict):
        acts = self._actions
        index = self._index
        for i in range(len(acts)):
            acts[i] = DEFAULT
        for a, act in actions.items():
            acts[index[a]] = act
        self._load(self._core.step(bytes(acts)))
        agents = self.agents
        reward = self._reward.tolist()
        alive = self._alive
        done = bool(self._done[0])
        obs = {a: self._obs[a] for a in agents}
        rewards = {a: reward[index[a]] for a in agents}
        terminations = {a: not alive[index[a]] for a in agents}
        truncations = dict.fromkeys(agents, done)
        infos = {a: self._infos[a] for a in agents}
        if done:
            self.agents = []
        elif not all(alive):
            self.agents = [a for a in agents if alive[index[a]]]
        return obs, rewards, terminations, truncations, infos

    def report(self) -> dict:
        """The mission's report so far, as ``hgmp run --json`` writes it."""
        return self._core.report()

    @property
    def seed_used(self) -> int:
        """The seed of the current (or next) mission."""
        return self._core.seed()

    def render(self):
        return None

    def close(self):
        pass
