"""The PettingZoo ParallelEnv: API conformance, determinism, contacts in the reward."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from collision_course.envs.pettingzoo_env import CollisionCourseParallelEnv  # noqa: E402
from conftest import SCENARIOS, make, scenario_dict  # noqa: E402


def head_on(**world):
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 6.0, **world})
    doc["robots"][0]["goal"] = [6.0, 0.0]
    doc["robots"][1]["goal"] = [-6.0, 0.0]
    return make(doc)


def strict_api_test(env, cycles):
    """parallel_api_test, with its warnings (a live agent missing from a dict, ...) as failures."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        parallel_api_test(env, num_cycles=cycles)


def test_parallel_api_test_passes():
    strict_api_test(CollisionCourseParallelEnv(SCENARIOS / "circle_swap_12.yaml"), 60)


def test_api_with_obstacles_walls_and_a_robot_without_goal():
    doc = scenario_dict(obstacles=[{"id": "o", "position": [0, 4], "heading": -90, "speed": 1, "radius": 0.3}],
                        walls=[{"kind": "segment", "points": [[-9, 8], [9, 8]]}])
    doc["robots"][0]["goal"] = [6.0, 0.0]
    strict_api_test(CollisionCourseParallelEnv(make(doc), neighbours=3), 80)


def test_observations_match_the_gymnasium_env_for_each_robot():
    """The vectorised observation of robot k is the single-agent env's for ego k."""
    gymnasium = pytest.importorskip("gymnasium")  # noqa: F841
    from collision_course.envs.gym_env import CollisionCourseEnv
    path = SCENARIOS / "crossing_equal.yaml"
    env = CollisionCourseParallelEnv(path, neighbours=3)
    obs, _ = env.reset(seed=2)
    for k, agent in enumerate(env.possible_agents):
        single, _ = CollisionCourseEnv(path, ego=k, neighbours=3).reset(seed=2)
        np.testing.assert_allclose(obs[agent], single, rtol=1e-6, atol=1e-6)


def test_one_agent_per_robot_and_spaces():
    env = CollisionCourseParallelEnv(SCENARIOS / "circle_swap_12.yaml", neighbours=4)
    obs, infos = env.reset(seed=3)
    ids = [r.id for r in env._base.robots]
    assert env.agents == env.possible_agents == ids and len(ids) == 12
    for a in env.agents:
        assert obs[a].shape == (3 + 6 * 4,) and env.observation_space(a).contains(obs[a])
        assert env.observation_space(a) is env.observation_space(a)
    assert env.state_space.contains(env.state())


def rollout(env, seed, steps=40):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(7)
    out = []
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, _ = env.step(actions)
        out.append((sorted(obs), np.concatenate([obs[a] for a in sorted(obs)]), sorted(rew.items()),
                    sorted(term.items())))
    return out


def test_deterministic_per_seed():
    env = CollisionCourseParallelEnv(SCENARIOS / "gen_circle_swap.yaml")
    a, b = rollout(env, 5), rollout(env, 5)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x[0] == y[0] and np.array_equal(x[1], y[1]) and x[2] == y[2] and x[3] == y[3]
    c = rollout(env, 6)
    assert any(not np.array_equal(x[1], y[1]) for x, y in zip(a, c))   # a new layout per seed


def test_contacts_are_in_the_reward():
    env = CollisionCourseParallelEnv(head_on(), time_penalty=0.0, progress_weight=0.0, contact_penalty=5.0)
    env.reset(seed=0)
    rewards, contacts = [], 0
    while env.agents:
        _, rew, _, _, infos = env.step({a: np.array([1.0, 0.0], np.float32) for a in env.agents})
        rewards.append(rew)
        contacts = max(contacts, infos["a"]["contacts"])
    assert contacts >= 1
    hit = [r for r in rewards if r["a"] < 0]
    assert hit and all(r["a"] == r["b"] == -5.0 for r in hit)     # both robots of the contact


def test_progress_and_termination_at_the_goal():
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 20.0})
    doc["robots"][0].update(goal=[-3.0, 4.0], heading=90)
    doc["robots"][1].update(goal=[3.0, -4.0], heading=-90)
    env = CollisionCourseParallelEnv(make(doc), time_penalty=0.0)
    env.reset(seed=0)
    total = {"a": 0.0, "b": 0.0}
    ended = {}
    while env.agents:
        _, rew, term, trunc, _ = env.step({a: np.array([0.0, 0.0], np.float32) for a in env.agents})
        for a, r in rew.items():
            total[a] += r
        ended.update({a: "terminated" for a, t in term.items() if t})
    assert ended == {"a": "terminated", "b": "terminated"}
    assert total["a"] == pytest.approx(4.0, abs=0.35)          # the distance it covered


def test_max_cycles_truncates_everyone():
    env = CollisionCourseParallelEnv(head_on(), max_cycles=5)
    env.reset(seed=1)
    for _ in range(5):
        _, _, _, trunc, _ = env.step({a: np.zeros(2, np.float32) for a in env.agents})
    assert all(trunc.values()) and env.agents == []


def test_docs_api_example_runs_as_written(monkeypatch):
    import re

    from conftest import ROOT
    text = (ROOT / "docs" / "api.md").read_text()
    section = text[text.index("## PettingZoo environment"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    exec(compile(code, "docs/api.md", "exec"), scope)
    env = scope["env"]
    assert env.agents == [] and set(scope["rewards"]) <= set(env.possible_agents)
