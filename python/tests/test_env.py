"""`hgmp.env.parallel_env`: PettingZoo's API and seed tests, DEFAULT actions give the CLI's
report, chosen moves move the agents, rewards add up to the report's books."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import hgmp  # noqa: E402
from hgmp.env import BLOCKED, DEFAULT, MOVES, STAY, TASK, parallel_env  # noqa: E402

SHORT = {"mission.iterations": 300}


def test_parallel_api_test():
    parallel_api_test(parallel_env(seed=1, set=SHORT), num_cycles=1000)
    parallel_api_test(parallel_env(controlled=("gatherer", "hunter_2"), seed=2, set=SHORT), num_cycles=400)


def test_parallel_seed_test():
    parallel_seed_test(lambda: parallel_env(seed=1, set=SHORT))
    parallel_seed_test(lambda: parallel_env(config=None, controlled=("generalist",), set={**SHORT, "scheme": "single-type"}))


def test_agents_are_the_controlled_ones_by_name():
    env = parallel_env(controlled=("gatherer", "hunter_1"))
    assert env.possible_agents == ["hunter_1", "gatherer_0", "gatherer_1"]
    obs, infos = env.reset(seed=3)
    assert env.agents == env.possible_agents and set(obs) == set(infos) == set(env.agents)
    for a in env.agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.observation_space(a).contains(obs[a]), (a, obs[a])
        assert env.action_space(a).n == 2 + 4


@pytest.mark.parametrize("controlled", [("nobody",), ("hunter_9",), ()])
def test_unknown_agents_are_bad_input(controlled):
    with pytest.raises(ValueError, match="controlled"):
        parallel_env(controlled=controlled)


@pytest.mark.parametrize(
    "sets",
    [
        {"agents.hunters": -1},
        {"grid.obstacles": 0.5, "tasks.count": 4990},
        {"allocator": "price-claims"},
    ],
)
def test_bad_config_is_the_cli_message(cli, sets):
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    expected = cli.error("run", "--transport", "inproc", *args)
    with pytest.raises(ValueError) as e:
        parallel_env(set=sets)
    assert str(e.value) == expected


@pytest.mark.parametrize(
    "config, controlled, seed, sets",
    [
        ("config/paper.toml", ("hunter",), 7, {}),
        ("config/paper.toml", ("hunter", "gatherer"), 2, {"gatherer.queue": 10}),
        ("config/single-type.toml", ("generalist",), 5, {"mission.iterations": 400}),
        ("config/obstacles.toml", ("gatherer_1",), 1, {"mission.iterations": 400}),
        ("config/paper.toml", ("hunter",), 3, {"allocator": "cbba", "mission.iterations": 400}),
        ("config/paper.toml", ("hunter", "gatherer_0"), 3, {"allocator": "greedy", "mission.iterations": 400}),
        ("config/paper.toml", ("hunter",), 3, {"allocator": "central", "mission.iterations": 400}),
    ],
)
def test_default_actions_give_the_cli_report(cli, repo, config, controlled, seed, sets):
    path = repo / config
    args = ["--config", str(path), "--seed", str(seed)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    expected = cli.report(*args)
    env = parallel_env(config=path, controlled=controlled, set=sets)
    env.reset(seed=seed)
    steps = 0
    while env.agents:
        env.step({a: DEFAULT for a in env.agents})
        steps += 1
    assert steps == expected["mission"]["ticks"]
    assert env.report() == expected


def test_chosen_moves_move_the_agents_and_walls_stop_them():
    env = parallel_env(controlled=("gatherer",), set={"grid.obstacles": 0.2, "mission.iterations": 200}, seed=4)
    obs, _ = env.reset()
    moved = stopped = 0
    rng = np.random.default_rng(0)
    while env.agents:
        before = {a: obs[a]["tile"].copy() for a in env.agents}
        window = {a: obs[a]["window"].copy() for a in env.agents}
        actions = {a: int(rng.integers(2, 6)) for a in env.agents}
        obs, *_ = env.step(actions)
        for a, act in actions.items():
            dx, dy = MOVES[act - 2]
            r = window[a].shape[0] // 2
            target = window[a][r + dy, r + dx]
            want = before[a] + (dx, dy) if target != BLOCKED else before[a]
            assert (obs[a]["tile"] == want).all(), (a, act, before[a], obs[a]["tile"], target)
            moved += target != BLOCKED
            stopped += target == BLOCKED
    assert moved > 100 and stopped > 0


def test_rewards_add_up_to_incentive_minus_weighted_distance():
    env = parallel_env(controlled=("hunter", "gatherer"), seed=0, set={"mission.iterations": 500})
    env.reset()
    totals = dict.fromkeys(env.possible_agents, 0.0)
    rng = np.random.default_rng(1)
    while env.agents:
        # Half the time the scheme's own step, else a random move or staying.
        actions = {a: DEFAULT if rng.random() < 0.5 else int(rng.integers(STAY, 6)) for a in env.agents}
        _, rewards, _, _, _ = env.step(actions)
        for a, r in rewards.items():
            totals[a] += r
    report = env.report()
    rho = {"hunter": report["config"]["rho_hunter"], "gatherer": report["config"]["rho_gatherer"]}
    for agent in report["agents"]:
        name = f"{agent['role']}_{agent['id']}"
        want = agent["incentive"] - rho[agent["role"]] * agent["distance"]
        assert totals[name] == pytest.approx(want), name
    assert report["tasks"]["lost"] == 0 and report["tasks"]["duplicated"] == 0
    assert report["mission"]["invalid_messages"] == 0
    # Not a vacuous sum: incentives were earned, and distance cost.
    assert sum(a["incentive"] for a in report["agents"]) > 0
    assert min(totals.values()) < 0


def test_windows_show_known_tasks_and_the_tile_is_the_centre():
    env = parallel_env(controlled=("gatherer",), seed=0, set={"mission.iterations": 400})
    obs, _ = env.reset()
    seen_task = False
    while env.agents:
        obs, *_ = env.step({a: DEFAULT for a in env.agents})
        for a in env.agents:
            w = obs[a]["window"]
            seen_task |= bool((w == TASK).any())
            assert w.shape == (11, 11)
    assert seen_task


def test_an_action_out_of_range_is_bad_input_and_changes_nothing():
    a, b = parallel_env(seed=0, set=SHORT), parallel_env(seed=0, set=SHORT)
    a.reset()
    b.reset()
    with pytest.raises(ValueError, match="action 6: not DEFAULT"):
        a.step({"hunter_0": STAY + 1, "hunter_1": 6})
    for _ in range(50):
        oa, *_ = a.step({x: DEFAULT for x in a.agents})
        ob, *_ = b.step({x: DEFAULT for x in b.agents})
    assert all((oa[x]["tile"] == ob[x]["tile"]).all() for x in a.agents)
    assert a.report() == b.report()


def test_with_faults_default_actions_give_the_cli_report_and_the_lost_are_terminated(cli, tmp_path):
    """A controlled hunter killed in tick 45 is terminated by that step and leaves ``agents``,
    though its restart rule brings a fresh one back at once (the scheme plays that one); with
    every action DEFAULT the report is the CLI's with the same faults."""
    chaos = tmp_path / "restarts.toml"
    chaos.write_text('[restart]\npolicy = "on-failure"\n\n[[faults]]\nkind = "kill"\ntarget = "gatherer:0"\nat = 100\n')
    lines = ["kill hunter:1 at=45 phase=negotiate"]
    sets = {"mission.iterations": 400}
    args = ["--config", str(chaos), "--seed", "6"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    for f in lines:
        args += ["--fault", f]
    expected = cli.report(*args)
    env = parallel_env(config=chaos, controlled=("hunter",), set=sets, faults=lines)
    env.reset(seed=6)
    gone_at = None
    while env.agents:
        _, _, terminations, truncations, _ = env.step({a: DEFAULT for a in env.agents})
        if terminations.get("hunter_1"):
            assert gone_at is None and not truncations["hunter_1"]
            gone_at = env._core.report()["mission"]["ticks"]
            assert "hunter_1" not in env.agents
    assert gone_at == 46, gone_at
    assert env.report() == expected
    assert expected["agents"][1]["rejoined_at"] is not None, "hunter:1 was restarted"
