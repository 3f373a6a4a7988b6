"""The package's plug-ins are found by their kinds and behave as their docstrings say."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from collision_course import MetricsCollector, Simulation, load_scenario
from collision_course.registry import POLICIES, PREDICTORS

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "crossing_tau.yaml"


def test_found_through_the_entry_points():
    assert PREDICTORS.get("tau").__module__ == "cc_example_plugins.predictors"
    assert POLICIES.get("yield_by_rank").__module__ == "cc_example_plugins.policies"


def test_tau_is_range_over_range_rate():
    tau = PREDICTORS.get("tau")
    judge = tau.__new__(tau)
    judge.options = tau.Options()
    dp = np.array([[5.0, 0.0], [5.0, 0.0], [5.0, 0.0]])
    dv = np.array([[-1.0, 0.0], [1.0, 0.0], [-1.0, 3.0]])      # closing, opening, closing while passing
    on, ttc = judge.judge(dp, dv, np.full(3, 1.0))
    assert on.tolist() == [True, False, True] and ttc[0] == 4.0


def test_the_lower_priority_robot_stops_and_nobody_touches():
    metrics = MetricsCollector()
    sim = Simulation(load_scenario(SCENARIO), listeners=[metrics])
    sim.run()
    stopped = {e["robot"] for e in sim.events if e["type"] == "maneuver" and e["action"] == "slow"}
    summary = metrics.summary(sim)
    assert stopped == {"north"} and summary["contacts"] == 0 and summary["goals_reached"] == 2
