"""Liveness: the symmetric swap, per-seed regeneration, priority ordering of delays, the one
deadlock rule."""
from __future__ import annotations

import json

import numpy as np

from collision_course.sim.liveness import DEADLOCK_FRACTION, DEADLOCK_WINDOW, ProgressWindow
from collision_course.study.compare import Source
from conftest import write_yaml

GENERATED = {"name": "gen", "seed": 3, "world": {"bounds": [-8, -8, 8, 8], "dt": 0.1, "duration": 6},
             "generate": {"kind": "random", "count": 8, "robot_radius": 0.25},
             "predictor": {"kind": "cpa", "horizon": 2.0}, "avoidance": {"kind": "none"}}


def layout(sc):
    return [(r.position, r.goal, r.speed) for r in sc.robots]


def test_every_seed_of_a_generated_scenario_is_its_own_layout(tmp_path):
    source = Source.from_path(write_yaml(tmp_path, GENERATED))
    a, b, again = source.at(3), source.at(4), source.at(4)
    assert a.seed == 3 and b.seed == 4
    assert layout(a) != layout(b)            # a new seed draws new robots
    assert layout(b) == layout(again)        # the same seed draws the same ones


def test_compare_runs_a_new_layout_per_seed(tmp_path, cli):
    path = write_yaml(tmp_path, GENERATED)
    code, _, _ = cli("compare", path, "--policies", "none", "--seeds", 3, "--out", tmp_path / "o", "--quiet")
    assert code == 0
    runs = json.loads((tmp_path / "o" / "compare.json").read_text())["runs"]
    assert [r["seed"] for r in runs] == [3, 4, 5]
    # the passive runs of different layouts travel different straight-line times
    times = {round(r["metrics"]["time_to_goal_mean"] or -1, 6) for r in runs}
    paths = {round(r["metrics"]["path_length_ratio_mean"], 6) for r in runs}
    assert len(times | paths) > 1 and len(paths) == 3


def test_deadlock_rule_is_progress_toward_the_goal():
    dt, n = 0.1, 3
    w = ProgressWindow(n, dt, np.ones(n))
    need = DEADLOCK_FRACTION * DEADLOCK_WINDOW        # m over the window at 1 m/s
    stuck = None
    for k in range(int(DEADLOCK_WINDOW / dt) + 2):
        # robot 0 advances at nominal speed, robot 1 at a tenth of what the rule needs,
        # robot 2 does not move but does not want to either
        dist = np.array([20.0 - k * dt, 20.0 - k * dt * need / DEADLOCK_WINDOW / 10, 20.0])
        stuck = w.update(dist, np.array([True, True, False]))
    assert stuck.tolist() == [False, True, False]
