"""The Gymnasium environment: the checker, determinism, rewards from pymunk's contacts, rendering."""
from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from collision_course.envs.gym_env import ENV_ID, HEAD, ROW, CollisionCourseEnv  # noqa: E402
from conftest import ROOT, SCENARIOS, make, scenario_dict, write_yaml  # noqa: E402

HEAD_ON = SCENARIOS / "head_on.yaml"

# a, b head-on on the x axis with goals behind each other; no avoidance
GOALS = [
    {"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2, "goal": [3.0, 0.0]},
    {"id": "b", "position": [3.0, 0.0], "heading": 180, "speed": 1.0, "radius": 0.2, "goal": [-3.0, 0.0]},
]


class Collect:
    """A listener keeping every event (the env's simulation keeps none itself)."""

    def __init__(self):
        self.events, self.flags = [], []

    def on_step(self, sim, record):
        self.events += record.events
        self.flags.append(np.asarray(record.flags).copy())

    def on_finish(self, sim, complete):
        pass


def to_goal(obs, gain=5.0, speed=0.0):
    """Steer toward the goal in the ego frame; speed 0 is half the top speed (the nominal one)."""
    return np.array([speed, np.clip(gain * math.atan2(obs[1], obs[0]), -1.0, 1.0)], np.float32)


def episode(env, seed, policy, steps=None):
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    for _ in range(steps or 10**9):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), infos, terminated, truncated


def test_check_env_passes_without_warnings():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, scenario=HEAD_ON, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_docs_example_runs(monkeypatch, capsys):
    text = (ROOT / "docs" / "api.md").read_text()
    section = text.split("## Gymnasium environment", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    exec(compile(code, "docs/api.md", "exec"), scope)
    assert scope["terminated"] and scope["episode_return"] > 0
    assert scope["info"]["contacts"] == 0 and scope["info"]["min_separation"] > 0
    assert scope["frame"].shape == (480, 480, 3) and scope["frame"].dtype == np.uint8
    assert capsys.readouterr().out.startswith("True")


def test_registered_ids_and_lazy_export():
    import collision_course

    for env_id in (ENV_ID, f"collision_course.envs.gym_env:{ENV_ID}"):
        env = gym.make(env_id, scenario=HEAD_ON)
        assert isinstance(env.unwrapped, CollisionCourseEnv)
        env.close()
    assert collision_course.CollisionCourseEnv is CollisionCourseEnv
    assert "CollisionCourseEnv" not in collision_course.__all__      # gymnasium stays optional


def test_same_seed_same_episode_new_seed_new_layout(tmp_path):
    doc = scenario_dict(world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 4.0},
                        generate={"kind": "random", "count": 8, "robot_radius": 0.2,
                                  "speed_range": [0.6, 1.2], "margin": 0.3},
                        sensing={"position_noise": 0.05, "velocity_noise": 0.1},
                        avoidance={"kind": "priority"})
    del doc["robots"]
    path = write_yaml(tmp_path, doc)

    def actions():
        rng = np.random.default_rng(0)
        return lambda obs: rng.uniform(-1, 1, 2)

    env = CollisionCourseEnv(path, neighbours=4)
    o1, r1, i1, *_ = episode(env, 3, actions())
    o2, r2, i2, *_ = episode(env, 3, actions())
    assert len(r1) == 40
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    assert [i["events"] for i in i1] == [i["events"] for i in i2]
    other = CollisionCourseEnv(path, neighbours=4)
    o3, *_ = episode(other, 4, actions())
    assert not np.array_equal(o1[0], o3[0])                 # seed 4: another random layout

    sc = make(doc)                                          # a Scenario object keeps its layout
    env = CollisionCourseEnv(sc, neighbours=4)
    a, ra, *_ = episode(env, 7, actions(), steps=15)
    b, rb, *_ = episode(env, 7, actions(), steps=15)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ra, rb)
    assert env.unwrapped.sim.scenario.seed == 7
    c, *_ = episode(env, 8, actions(), steps=15)
    np.testing.assert_array_equal(a[0], c[0])               # same layout ...
    assert not np.array_equal(a, c)                         # ... other sensing noise


def test_unseeded_resets_follow_the_first_seed():
    env = CollisionCourseEnv(HEAD_ON)
    env.reset(seed=11)
    seeds = [env.reset()[1]["seed"] for _ in range(3)]
    env.reset(seed=11)
    assert [env.reset()[1]["seed"] for _ in range(3)] == seeds


def test_driving_straight_to_the_goal_on_an_empty_scenario():
    sc = make(scenario_dict(robots=[dict(GOALS[0], heading=90)]))   # facing away; the goal is east
    env = CollisionCourseEnv(sc, render_mode="rgb_array")
    obs, rewards, infos, terminated, truncated = episode(env, 0, lambda o: to_goal(o, speed=1.0))
    assert terminated and not truncated
    assert rewards.sum() > 0 and infos[-1]["contacts"] == 0
    assert infos[-1]["events"] == [{"t": infos[-1]["t"], "type": "goal_reached", "robot": "a"}]
    assert infos[-1]["distance_to_goal"] <= 0.2 and math.isinf(infos[-1]["min_separation"])
    assert not obs[:, HEAD:].any()                          # no neighbours: all padding
    # progress telescopes: the return is the distance covered less the time penalty
    assert rewards.sum() == pytest.approx(6.0 - infos[-1]["distance_to_goal"] - 0.01 * len(rewards))
    assert len(rewards) < 40                                # 6 m at up to 2 m/s, dt 0.1
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(2))


def test_head_on_contact_is_penalised_as_pymunk_reports_it():
    from collision_course import Simulation

    sc = make(scenario_dict(robots=GOALS))                  # avoidance none
    env = CollisionCourseEnv(sc, ego="a", contact_penalty=5.0)
    # speed 0 = nominal, no turn = straight at the goal: exactly what the scenario would do
    obs, rewards, infos, *_ = episode(env, 0, lambda o: np.zeros(2))
    hits = [k for k, i in enumerate(infos) if any(e["type"] == "contact" for e in i["events"])]
    assert hits, "no contact on a head-on course"
    k = hits[0]
    assert infos[k]["reward_parts"]["contact"] == -5.0 and rewards[k - 1] < -4.0
    assert infos[k]["contacts"] == 1 and infos[-1]["contacts"] >= 1
    assert infos[-1]["min_separation"] < 0.05
    # the same contact, at the same time and place, as the plain simulation (pymunk's begin)
    sim = Simulation(sc)
    sim.run()
    truth = [e for e in sim.events if e["type"] == "contact"]
    seen = [e for i in infos for e in i["events"] if e["type"] == "contact"]
    assert seen == truth


def test_the_other_robots_still_avoid_by_their_policy():
    def run(sc):
        seen = Collect()
        env = CollisionCourseEnv(sc, ego="b", listeners=[seen])   # equal priorities: the lower id (a) turns
        env.reset(seed=0)
        done = False
        while not done:
            *_, terminated, truncated, info = env.step(np.zeros(2))    # b ignores a
            done = terminated or truncated
        return seen, info

    avoid, info = run(CollisionCourseEnv(HEAD_ON)._base)
    assert any(e["type"] == "maneuver" and e["robot"] == "a" for e in avoid.events)
    assert not any(e["type"] == "maneuver" and e["robot"] == "b" for e in avoid.events)
    assert all(f[1] == 0 for f in avoid.flags)              # the ego's flags are always 0
    assert info["contacts"] == 0 and info["min_separation"] > 0
    blind, info = run(CollisionCourseEnv(HEAD_ON)._base.model_copy(
        update={"avoidance": make(scenario_dict()).avoidance}))
    assert info["contacts"] >= 1                            # without a's avoidance they touch


def test_actions_are_clipped_and_nan_is_zero():
    def obs_after(actions):
        env = CollisionCourseEnv(HEAD_ON)
        env.reset(seed=0)
        return [env.step(np.array(a, np.float32))[0] for a in actions]

    np.testing.assert_array_equal(obs_after([[5, -7], [9, 9]]), obs_after([[1, -1], [1, 1]]))
    np.testing.assert_array_equal(obs_after([[np.nan, np.nan]]), obs_after([[0, 0]]))
    env = CollisionCourseEnv(HEAD_ON)
    obs, _ = env.reset(seed=0)
    top = env.sim.table.top_speed[0]
    for _ in range(5):
        obs, *_ = env.step(np.array([1.0, 0.0]))
    assert obs[2] == pytest.approx(top, rel=1e-3)           # +1: full speed
    for _ in range(5):
        obs, *_ = env.step(np.array([-1.0, 0.0]))
    assert obs[2] == pytest.approx(0.0, abs=1e-3)           # -1: stopped, never backwards
    h0 = env.sim.heading[0]
    env.step(np.array([-1.0, 1.0]))                         # +1: the full turn rate, to the left
    assert env.sim.heading[0] - h0 == pytest.approx(math.radians(180) * env.sim.dt)


def test_observation_layout_nearest_first_and_padded():
    robots = [
        {"id": "e", "position": [0.0, 0.0], "heading": 90, "speed": 1.0, "radius": 0.2, "goal": [0.0, 4.0]},
        {"id": "far", "position": [5.0, 0.0], "heading": 0, "speed": 0.0, "radius": 0.2},
        {"id": "near", "position": [0.0, 2.0], "heading": 0, "speed": 0.5, "radius": 0.3},
    ]
    obstacles = [{"id": "o", "position": [-3.0, 0.0], "heading": 0, "speed": 0.0, "radius": 0.5}]
    sc = make(scenario_dict(robots=robots, obstacles=obstacles))
    env = CollisionCourseEnv(sc, neighbours=4)
    obs, info = env.reset(seed=0)
    assert obs.shape == (HEAD + ROW * 4,) and obs.dtype == np.float32 and obs in env.observation_space
    # the ego heads north (its goal): ego x is world north, ego y is world west
    np.testing.assert_allclose(obs[:2], [4.0, 0.0], atol=1e-6)
    rows = obs[HEAD:].reshape(4, ROW)
    np.testing.assert_allclose(rows[0], [1, 2.0, 0.0, -1.0, -0.5, 0.5], atol=1e-6)   # near
    np.testing.assert_allclose(rows[1], [1, 0.0, 3.0, -1.0, 0.0, 0.7], atol=1e-6)    # o (gap 2.3)
    np.testing.assert_allclose(rows[2], [1, 0.0, -5.0, -1.0, 0.0, 0.4], atol=1e-6)   # far
    assert not rows[3].any()                                                          # padding
    assert info["min_separation"] == pytest.approx(1.5)
    ranged = make(scenario_dict(robots=robots, obstacles=obstacles, sensing={"range": 4.0}))
    obs, _ = CollisionCourseEnv(ranged, neighbours=2).reset(seed=0)
    assert obs[HEAD::ROW].tolist() == [1.0, 1.0]            # far is out of range; K=2 of 2 left
    obs, _ = CollisionCourseEnv(sc, neighbours=0).reset(seed=0)
    assert obs.shape == (HEAD,)


def test_rgb_array_frames():
    env = CollisionCourseEnv(HEAD_ON, render_mode="rgb_array", render_size=(320, 240))
    assert env.metadata["render_fps"] == pytest.approx(10.0)
    env.reset(seed=0)
    first = env.render()
    for _ in range(5):
        env.step(np.zeros(2))
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3       # a picture, not a blank
    assert not np.array_equal(first, frame)                       # the robots moved
    plain = CollisionCourseEnv(HEAD_ON)
    plain.reset(seed=0)
    assert plain.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        CollisionCourseEnv(HEAD_ON, render_mode="human")


def test_bad_ego_is_refused():
    with pytest.raises(ValueError, match="no such robot"):
        CollisionCourseEnv(HEAD_ON, ego="zz")
    with pytest.raises(ValueError, match="robot index"):
        CollisionCourseEnv(HEAD_ON, ego=5)
    with pytest.raises(ValueError, match="no goal"):
        CollisionCourseEnv(make(scenario_dict()))
