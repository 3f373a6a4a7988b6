"""The learning environments follow the drive: wheel speeds, speed + steering (envs/drive_actions.py)."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from collision_course.envs.gym_env import CollisionCourseEnv  # noqa: E402
from collision_course.envs.pettingzoo_env import CollisionCourseParallelEnv  # noqa: E402
from conftest import make, scenario_dict  # noqa: E402

DIFF = {"model": "diff_drive", "track_width": 0.35, "max_wheel_speed": 1.2, "max_wheel_accel": 1.5}
CAR = {"model": "ackermann", "wheelbase": 0.5, "max_steer": 35.0, "max_steer_rate": 90.0, "max_accel": 1.0}


def _scenario(drive, policy="priority_orca"):
    robots = [{"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2, "goal": [3.0, 1.0]},
              {"id": "b", "position": [3.0, 0.0], "heading": 180, "speed": 1.0, "radius": 0.2, "goal": [-3.0, 1.0]}]
    return make(scenario_dict(robots=robots, world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 5.0,
                                                    "drive": drive}, avoidance={"kind": policy}))


@pytest.mark.parametrize("drive", [DIFF, CAR])
def test_check_env_passes_with_a_drive(drive):
    from gymnasium.utils.env_checker import check_env
    env = CollisionCourseEnv(_scenario(drive))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("drive", [DIFF, CAR])
def test_parallel_api_test_passes_with_a_drive(drive):
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        parallel_api_test(CollisionCourseParallelEnv(_scenario(drive, "none")), num_cycles=40)


def test_a_diff_drive_egos_action_is_its_wheel_speeds():
    env = CollisionCourseEnv(_scenario(DIFF))
    env.reset(seed=0)
    kin = env.sim.kinematics
    for _ in range(20):                       # left wheel back, right wheel full ahead: spins left
        env.step(np.array([-0.5, 1.0], np.float32))
    assert kin.wheels[0] == pytest.approx([-0.6, 1.2])
    assert kin.turn[0] == pytest.approx(1.8 / 0.35)


def test_a_car_egos_action_is_speed_and_steering():
    env = CollisionCourseEnv(_scenario(CAR))
    env.reset(seed=0)
    kin = env.sim.kinematics
    before = kin.steer[0]
    env.step(np.array([1.0, 1.0], np.float32))
    assert kin.steer[0] - before == pytest.approx(math.radians(9.0))     # 90 deg/s for 0.1 s
    for _ in range(20):
        env.step(np.array([0.0, -1.0], np.float32))                   # half of top speed, full right
    assert kin.steer[0] == pytest.approx(-math.radians(35.0))
    assert kin.speed[0] == pytest.approx(0.5 * env.sim.table.top_speed[0])
    assert kin.turn[0] == pytest.approx(kin.speed[0] * math.tan(-math.radians(35.0)) / 0.5)


def test_pettingzoo_agents_drive_their_wheels():
    env = CollisionCourseParallelEnv(_scenario(DIFF, "none"))
    env.reset(seed=0)
    for _ in range(20):
        env.step({"a": np.array([1.0, 1.0], np.float32), "b": np.array([0.5, -0.5], np.float32)})
    assert env.sim.kinematics.wheels == pytest.approx(np.array([[1.2, 1.2], [0.6, -0.6]]))
