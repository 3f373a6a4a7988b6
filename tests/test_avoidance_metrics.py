"""The avoidance metrics on hand-made trajectories, where every number is known in advance."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from collision_course.scenario import load_scenario
from collision_course.sim.state import BodyTable
from collision_course.sim.steering import Steering
from collision_course.study.avoidance_metrics import AvoidanceMetrics, passive_twin_contacts
from conftest import SCENARIOS, make, scenario_dict

approx = lambda x: pytest.approx(x, abs=1e-5)  # noqa: E731  (metrics are rounded to 6 digits)

DT = 0.5


def fake_sim(sc, t_end, pos_end, done_end):
    """What a listener may read of the simulation: table, dt, t, state(), avoidance_spec, scenario."""
    table = BodyTable.from_scenario(sc)
    return SimpleNamespace(nr=len(sc.robots), table=table, dt=DT, t=t_end,
                           state=lambda: {"pos": pos_end, "done": done_end},
                           avoidance_spec=SimpleNamespace(kind="none"), scenario=sc)


def fake_record(sc, pos, done, events):
    """A StepRecord's fields the avoidance metrics read, goals from the scenario's steering."""
    st = Steering(sc, DT)
    return SimpleNamespace(pos=pos, done=done, events=events, goal=st.goal.copy(), has_goal=st.has_goal,
                           goal_tolerance=st.tolerance)


def test_metrics_of_three_known_paths():
    # a: straight at 1 m/s to a goal 4.2 m away (tolerance 0.2): 4 s, exactly nominal
    # b: from (0, 3) to a goal at (4, 7.2), 5.8 m away (5.6 m to arrive): an L-shaped detour
    #    of 8 m, 4 east then 4 north to (4, 7), arriving at 8 s instead of 5.6 s
    # c: never moves for 10 s although its goal is 5 m away: one deadlock, no arrival
    robots = [{"id": "a", "position": [0.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2, "goal": [4.2, 0.0]},
              {"id": "b", "position": [0.0, 3.0], "heading": 0, "speed": 1.0, "radius": 0.2, "goal": [4.0, 7.2],
               "priority": 9},
              {"id": "c", "position": [-5.0, -5.0], "heading": 0, "speed": 1.0, "radius": 0.2, "goal": [0.0, -5.0]}]
    sc = make(scenario_dict(robots=robots))
    steps = 21                                     # records at t = 0, 0.5, ..., 10
    pos = np.zeros((steps, 3, 2))
    for k in range(steps):
        t = k * DT
        pos[k, 0] = [min(t, 4.0), 0.0]
        pos[k, 1] = [min(t, 4.0), 3.0 + min(max(t - 4.0, 0.0), 4.0)]
        pos[k, 2] = [-5.0, -5.0]
    sim = fake_sim(sc, steps * DT, pos[-1], np.array([True, True, False]))
    m = AvoidanceMetrics()
    for k in range(steps):
        t = k * DT
        events = []
        if t == 3.5:
            events.append({"t": 4.0, "type": "goal_reached", "robot": "a"})
            events.append({"t": 3.5, "type": "contact", "a": "a", "b": "c"})
            events.append({"t": 3.5, "type": "maneuver", "robot": "b", "action": "turn"})
            events.append({"t": 3.6, "type": "maneuver", "robot": "b", "action": "restore"})
        if t == 7.5:
            events.append({"t": 8.0, "type": "goal_reached", "robot": "b"})
            events.append({"t": 7.5, "type": "contact", "a": "b", "b": "wall", "wall": "bounds"})
        done = np.array([t > 3.5, t > 7.5, False])
        sim.t = t + DT
        m.on_step(sim, fake_record(sc, pos[k], done, events))
    m.on_finish(sim, True)
    out = m.metrics(sim)
    assert out["robot_contacts"] == 1 and out["robot_wall_contacts"] == 1
    assert out["contact_rate_per_robot_hour"] == approx(1 / (3 * sim.t / 3600))
    assert out["risk_ratio"] == approx(1.0)            # this run is its own passive twin
    assert out["success"] is False and out["arrived"] == 2
    per = out["per_robot"]
    assert per["a"]["nominal_time"] == approx(4.0) and per["a"]["extra_time_ratio"] == approx(0.0)
    assert per["b"]["nominal_time"] == approx(5.6)
    assert per["b"]["path_length"] == approx(8.0)
    assert per["a"]["path_length"] == approx(4.0)
    assert out["top_priority_extra_time_ratio"] == approx(8.0 / 5.6 - 1)
    assert out["maneuvers_per_robot"] == approx(1 / 3)
    assert out["deadlocks"] == 1 and out["deadlocked_robots"] == 1
    assert out["efficacy"] == approx(np.mean([1.0, 5.6 / 8.0, 0.0]))
    assert out["path_length_ratio_mean"] == approx(np.mean([1.0, 8.0 / 5.6, 0.0]))


def test_passive_twin_of_the_thesis_scenario_touches_once():
    assert passive_twin_contacts(load_scenario(SCENARIOS / "thesis_two_robots.yaml")) == 1


def test_run_simulates_the_passive_twin_only_when_asked(tmp_path):
    from collision_course.study import avoidance_metrics
    from collision_course.study.runner import run_to_folder

    sc = load_scenario(SCENARIOS / "thesis_two_robots.yaml")
    avoidance_metrics._TWINS.clear()
    plain = run_to_folder(sc, tmp_path / "plain")
    assert plain["risk_ratio"] is None and plain["passive_twin_contacts"] is None
    assert plain["risk_ratio_source"].startswith("not computed")
    assert not avoidance_metrics._TWINS                    # no second simulation was run
    asked = run_to_folder(sc, tmp_path / "asked", risk_ratio=True)
    assert asked["passive_twin_contacts"] == 1 and asked["risk_ratio"] == 0.0
    assert asked["risk_ratio_source"] == avoidance_metrics.TWIN_SOURCE
    assert json.loads((tmp_path / "asked" / "metrics.json").read_text())["risk_ratio_source"] == avoidance_metrics.TWIN_SOURCE


def test_a_trip_shorter_than_one_control_step_has_no_extra_time():
    # one robot 1.5 cm outside its goal's tolerance, one 2 m from its goal: arrival is checked
    # once a step (0.1 s), so the first arrives at the first step whatever it does; its "extra
    # time" would be 0.1 s over a 0.015 s trip. Only the second has a trip to time.
    from collision_course import Simulation
    from collision_course.study.metrics import MetricsCollector
    robots = [{"id": "near", "position": [0.0, 0.0], "goal": [0.265, 0.0], "heading": 0.0, "speed": 1.0,
               "radius": 0.25},
              {"id": "far", "position": [0.0, 3.0], "goal": [2.25, 3.0], "heading": 0.0, "speed": 1.0,
               "radius": 0.25}]
    sc = make(scenario_dict(robots=robots, world={"bounds": [-5, -5, 5, 5], "dt": 0.1, "duration": 5},
                            avoidance={"kind": "none"}))
    collector = MetricsCollector()
    sim = Simulation(sc, listeners=[collector]).run()
    per = collector.summary(sim)["per_robot"]
    assert per["near"]["time_to_goal"] == approx(0.1) and per["near"]["nominal_time"] == approx(0.015)
    assert per["near"]["extra_time_ratio"] is None
    assert per["far"]["nominal_time"] == approx(2.0) and per["far"]["extra_time_ratio"] is not None
    assert per["far"]["extra_time_ratio"] == pytest.approx(0.0, abs=0.06)
