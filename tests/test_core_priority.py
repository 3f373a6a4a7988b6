"""The thesis's priority rules 1-3, and both thesis scenarios' outcomes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from collision_course import Simulation, load_scenario
from collision_course.policies import POLICIES, SLOW, SPEED_UP, TURN, Command, Context
from collision_course.predictors import Forecast
from collision_course.sim.state import BodyTable, Observation
from conftest import SCENARIOS, make, scenario_dict


def three_robots(priorities, ids=("a", "b", "c")):
    robots = [{"id": ids[k], "position": [k * 2.0 - 2, 0], "heading": 90, "speed": 1.0, "radius": 0.2,
               "priority": p, "max_speed": 1.5} for k, p in enumerate(priorities)]
    return make(scenario_dict(robots=robots))


def adjust(sc, pairs, **opts):
    table = BodyTable.from_scenario(sc)
    cls = POLICIES.get("priority")
    policy = cls(cls.Options.model_validate(opts), table, sc)
    i = np.array([p[0] for p in pairs], dtype=np.int64)
    j = np.array([p[1] for p in pairs], dtype=np.int64)
    fc = Forecast("test", i, j, np.ones(len(i)))
    n = table.n
    obs = Observation(0.0, 0, np.zeros((n, 2)), np.zeros((n, 2)), table)
    pref = Command(np.full(table.n_robots, math.pi / 2), np.ones(table.n_robots))
    return policy.adjust(obs, pref, fc, Context(table, np.zeros(table.n_robots, bool), 0.1))


def test_lower_priority_slows():
    cmd, flags = adjust(three_robots([5, 1, 0]), [(0, 1)])
    assert list(flags) == [0, SLOW, 0]
    assert cmd.speed.tolist() == [1.0, 0.5, 1.0]


def test_speed_up_mode_higher_speeds_within_max_speed():
    cmd, flags = adjust(three_robots([5, 1, 0]), [(0, 1)], mode="speed_up")
    assert list(flags) == [SPEED_UP, 0, 0]
    assert cmd.speed[0] == pytest.approx(1.5)    # 1/0.5 = 2x, capped at max_speed 1.5


@pytest.mark.parametrize("direction,sign", [("right", -1), ("left", 1)])
def test_equal_priority_lower_id_turns(direction, sign):
    sc = three_robots([1, 1, 1], ids=("zed", "amy", "bob"))
    cmd, flags = adjust(sc, [(0, 1)], turn_direction=direction)
    assert list(flags) == [0, TURN, 0]            # 'amy' < 'zed'
    assert cmd.heading[1] == pytest.approx(math.pi / 2 + sign * math.radians(30))
    assert cmd.heading[0] == pytest.approx(math.pi / 2)


def test_many_conflicts_take_the_most_restrictive_change():
    sc = three_robots([1, 1, 5])
    cmd, flags = adjust(sc, [(0, 1), (0, 2)])
    assert flags[0] == SLOW | TURN                # slows for c, turns for b
    assert cmd.speed[0] == 0.5 and cmd.speed[1] == 1.0


def test_robot_yields_to_an_obstacle():
    doc = scenario_dict(obstacles=[{"id": "o", "position": [0, 5], "heading": -90, "speed": 1.0, "radius": 0.5}])
    sc = make(doc)
    cmd, flags = adjust(sc, [(0, 2)], mode="speed_up")
    assert flags[0] == SLOW


def run(path, avoidance=None):
    from collision_course.scenario.schema import PluginSpec
    sc = load_scenario(path)
    spec = PluginSpec(kind=avoidance) if avoidance else None
    return Simulation(sc, avoidance=spec).run()


def test_thesis_two_robots_touch_without_avoidance():
    sim = run(SCENARIOS / "thesis_two_robots.yaml", "none")
    first = [e for e in sim.events if e["type"] == "contact" and e["b"] != "wall"][0]
    assert (first["a"], first["b"]) == ("r1", "r2")
    assert 2.6 <= first["t"] <= 2.67


def test_thesis_two_robots_priority_r2_slows_and_r1_passes_first():
    sim = run(SCENARIOS / "thesis_two_robots.yaml")
    assert not [e for e in sim.events if e["type"] == "contact" and e["b"] != "wall"]
    slows = [e for e in sim.events if e["type"] == "maneuver" and e["action"] == "slow"]
    assert slows and {e["robot"] for e in slows} == {"r2"}
    restores = [e for e in sim.events if e["type"] == "maneuver" and e["action"] == "restore"]
    assert restores                                # back to nominal speed afterwards
    pos = sim.state()["pos"]
    assert pos[0, 1] < -4.0                        # r1 went on through the crossing


def test_thesis_two_robots_r1_crosses_first():
    from collision_course.sim.simulation import StepRecord  # noqa: F401
    sc = load_scenario(SCENARIOS / "thesis_two_robots.yaml")
    crossed = {}

    class Watch:
        def on_step(self, sim, rec):
            if rec.pos[0, 1] <= 0 and "r1" not in crossed:
                crossed["r1"] = rec.t
            if rec.pos[1, 0] <= 0 and "r2" not in crossed:
                crossed["r2"] = rec.t

        def on_finish(self, sim, complete):
            pass

    Simulation(sc, listeners=[Watch()]).run()
    assert crossed["r1"] < crossed["r2"]


def test_ten_robots_every_robot_checked_against_every_other():
    sim = run(SCENARIOS / "thesis_ten_robots.yaml", "none")
    partners = {(f"r{k}", f"r{k + 1}") for k in range(1, 10, 2)}
    warned = {(e["a"], e["b"]) for e in sim.events if e["type"] == "warning"}
    assert partners & warned                       # the thesis's fixed pairs are examined...
    assert warned - partners                       # ...and so are pairs across them (Figure 9)
    robots = load_scenario(SCENARIOS / "thesis_ten_robots.yaml").robots
    assert [r.priority for r in robots] == [10, 1, 11, 1, 1, 11, 1, 1, 10, 1]
    assert [r.speed for r in robots] == [1.0, 1.2] * 5


def test_ten_robots_priority_spares_pair_one():
    sim = run(SCENARIOS / "thesis_ten_robots.yaml")
    touched = {(e["a"], e["b"]) for e in sim.events if e["type"] == "contact"}
    assert ("r1", "r2") not in touched
