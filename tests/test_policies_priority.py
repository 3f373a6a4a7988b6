"""The robust `priority` policy on small cases with known outcomes, and the unicycle limits."""
from __future__ import annotations

import math

import numpy as np
import pytest

from collision_course import Simulation, load_scenario
from collision_course.policies import POLICIES, SLOW, TURN, Command, Context
from collision_course.predictors import Forecast
from collision_course.scenario.schema import PluginSpec
from collision_course.sim.state import BodyTable, Observation
from conftest import SCENARIOS, make, scenario_dict


def robot(rid, pos, heading, goal=None, priority=0, speed=1.0, **extra):
    r = {"id": rid, "position": list(pos), "heading": heading, "speed": speed, "radius": 0.2,
         "priority": priority, **extra}
    if goal is not None:
        r["goal"] = list(goal)
    return r


def test_thesis_scenario_slows_once_and_restores_once_despite_a_flickering_predictor():
    sim = Simulation(load_scenario(SCENARIOS / "thesis_two_robots.yaml")).run()
    ends = [e for e in sim.events if e["type"] == "warning_end"]
    moves = [(e["robot"], e["action"]) for e in sim.events if e["type"] == "maneuver"]
    assert len(ends) >= 2                         # LOS drops the warning and finds it again...
    assert moves == [("r2", "slow"), ("r2", "restore")]   # ...the commands do not chatter
    assert not [e for e in sim.events if e["type"] == "contact"]


def test_yielding_robot_stops_when_half_speed_would_still_touch():
    sc = make(scenario_dict(robots=[robot("a", (-1.0, 0.0), 0, priority=5), robot("b", (0.0, -0.6), 90, priority=1)]))
    table = BodyTable.from_scenario(sc)
    policy = POLICIES.get("priority")(POLICIES.get("priority").Options(), table, sc)
    obs = Observation(0.0, 0, np.array([[-1.0, 0.0], [0.0, -0.6]]), np.array([[1.0, 0.0], [0.0, 1.0]]), table)
    pref = Command(np.array([0.0, math.pi / 2]), np.array([1.0, 1.0]))
    fc = Forecast("test", np.array([0]), np.array([1]), np.array([0.5]))
    cmd, flags = policy.adjust(obs, pref, fc, Context(table, np.zeros(2, bool), 0.1))
    assert flags[1] == SLOW and flags[0] == 0
    assert cmd.speed[1] == 0.0 and cmd.speed[0] == 1.0      # 0.5 and 0.25 both still touch; a stop clears


def test_the_lower_priority_robot_yields_and_the_higher_passes_first():
    doc = scenario_dict(robots=[robot("hi", (-4.0, 0.0), 0, goal=(4.0, 0.0), priority=5),
                                robot("lo", (0.0, -4.0), 90, goal=(0.0, 4.0), priority=1)],
                        avoidance={"kind": "priority"}, world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 12})
    sim = Simulation(make(doc)).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    arrivals = [e["robot"] for e in sim.events if e["type"] == "goal_reached"]
    assert arrivals == ["hi", "lo"]
    assert {e["robot"] for e in sim.events if e["type"] == "maneuver" and e["action"] == "slow"} == {"lo"}


@pytest.mark.parametrize("direction,sign", [("right", -1.0), ("left", 1.0)])
def test_turn_direction_sets_the_side_of_the_pass(direction, sign):
    doc = scenario_dict(robots=[robot("a", (-4.0, 0.0), 0, goal=(4.0, 0.0)), robot("b", (4.0, 0.0), 180, goal=(-4.0, 0.0))],
                        avoidance={"kind": "priority", "turn_direction": direction},
                        world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 14})
    ys = []

    class Watch:
        def on_step(self, sim, rec):
            ys.append(rec.pos[0, 1])

        def on_finish(self, sim, complete):
            pass

    sim = Simulation(make(doc), listeners=[Watch()]).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    extreme = max(ys, key=abs)
    assert sign * extreme > 0.2                     # 'a' (the lower id) swerved to that side
    assert len([e for e in sim.events if e["type"] == "goal_reached"]) == 2


def blocked(**options):
    """'a' must pass 'b', parked on its goal right in a's path (b has higher priority)."""
    doc = scenario_dict(robots=[robot("a", (-4.0, 0.0), 0, goal=(4.0, 0.0), priority=0),
                                robot("b", (0.0, 0.0), 0, goal=(0.0, 0.0), priority=5)],
                        avoidance={"kind": "priority", **options}, predictor={"kind": "cpa", "horizon": 3.0},
                        world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 25})
    return Simulation(make(doc)).run()


def test_deadlock_behind_a_parked_robot_is_broken():
    sim = blocked()
    a_goal = [e for e in sim.events if e["type"] == "goal_reached" and e["robot"] == "a"]
    assert a_goal
    assert ("a", "turn") in [(e["robot"], e["action"]) for e in sim.events if e["type"] == "maneuver"]
    stuck = blocked(deadlock_window=1000.0)       # detection off: a waits for ever
    assert not [e for e in stuck.events if e["type"] == "goal_reached" and e["robot"] == "a"]


def test_walls_make_robots_turn_away():
    doc = scenario_dict(robots=[robot("a", (-3.0, 0.4), 0)],
                        walls=[{"id": "w", "kind": "segment", "points": [[0, -2], [0, 2]]}],
                        avoidance={"kind": "priority"}, predictor={"kind": "cpa", "horizon": 3.0})
    sim = Simulation(make(doc)).run()
    actions = {e["action"] for e in sim.events if e["type"] == "maneuver"}
    assert {"slow", "turn"} <= actions


@pytest.mark.filterwarnings("ignore::collision_course.policies.base.DriveWarning")   # tests/test_drives.py
def test_unicycle_limits_bound_turn_rate_and_acceleration():
    doc = scenario_dict(robots=[robot("a", (0.0, 0.0), 0, goal=(0.0, 5.0), speed=1.0, max_turn_rate=45.0, max_accel=0.5)],
                        world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 3})
    sim = Simulation(make(doc), avoidance=PluginSpec(kind="priority"))
    cmds = [sim.step().command for _ in range(12)]
    h = np.unwrap([c.heading[0] for c in cmds])
    assert np.all(np.abs(np.diff(h)) <= math.radians(45.0) * 0.1 + 1e-9)
    assert h[0] == pytest.approx(math.radians(4.5))          # started at 0 deg, not at the goal bearing
    assert h[-1] == pytest.approx(math.radians(54.0))


def test_without_limits_commands_are_unchanged():
    doc = scenario_dict(robots=[robot("a", (0.0, 0.0), 0, goal=(0.0, 5.0))])
    sim = Simulation(make(doc))
    assert sim.step().command.heading[0] == pytest.approx(math.pi / 2)


def test_acceleration_limit_ramps_speed():
    from collision_course.sim.kinematics import Kinematics
    sc = make(scenario_dict(robots=[robot("a", (0.0, 0.0), 0, speed=1.0, max_accel=0.5)]))
    kin = Kinematics(sc)
    stop = Command(np.array([0.0]), np.array([0.0]))
    speeds = [kin.limit(stop, np.array([False]), 0.1).speed[0] for _ in range(3)]
    assert speeds == pytest.approx([0.95, 0.9, 0.85])
    # an arrived robot brakes as hard as its drive can, not at once (docs/kinematics.md)
    assert kin.limit(stop, np.array([True]), 0.1).speed[0] == pytest.approx(0.8)


def test_braked_robots_stop_whatever_the_policy_commands_even_without_limits():
    from collision_course.sim.kinematics import Kinematics
    sc = make(scenario_dict(robots=[robot("a", (0.0, 0.0), 0), robot("b", (0.0, 3.0), 0)]))
    kin = Kinematics(sc)
    assert not kin.active
    cmd = Command(np.array([0.0, 1.0]), np.array([1.0, 1.0]))
    out = kin.limit(cmd, np.array([True, False]), 0.1)
    assert out.speed.tolist() == [0.0, 1.0] and cmd.speed.tolist() == [1.0, 1.0]   # a copy
    assert kin.limit(cmd, np.array([False, False]), 0.1) is cmd                   # nothing to brake


def one_step(robots, pos, vel, pairs, walls=(), **options):
    """One `adjust` of `priority` on a hand-made observation; preferred = the current velocities."""
    sc = make(scenario_dict(robots=robots, walls=list(walls)))
    table = BodyTable.from_scenario(sc)
    cls = POLICIES.get("priority")
    policy = cls(cls.Options.model_validate(options), table, sc)
    pos, vel = np.array(pos, float), np.array(vel, float)
    obs = Observation(0.0, 0, pos, vel, table)
    pref = Command(np.arctan2(vel[:, 1], vel[:, 0]), np.hypot(vel[:, 0], vel[:, 1]))
    i = np.array([p[0] for p in pairs], np.int64)
    j = np.array([p[1] for p in pairs], np.int64)
    fc = Forecast("test", i, j, np.ones(len(i)))
    return policy.adjust(obs, pref, fc, Context(table, np.zeros(table.n_robots, bool), 0.1))


def test_a_turn_into_a_wall_is_rejected_for_the_other_side():
    robots = [robot("a", (0.0, 0.0), 0), robot("b", (3.0, 0.0), 180)]
    wall = {"id": "w", "kind": "segment", "points": [[-5, -0.6], [5, -0.6]]}   # right beside a
    cmd, flags = one_step(robots, [(0, 0), (3, 0)], [(1, 0), (-1, 0)], [(0, 1)], walls=[wall])
    assert flags[0] & TURN and flags[1] == 0
    assert cmd.heading[0] == pytest.approx(math.radians(30))     # left: every right turn meets the wall
    assert cmd.speed[0] == 1.0
    cmd, _ = one_step(robots, [(0, 0), (3, 0)], [(1, 0), (-1, 0)], [(0, 1)], walls=[wall], other_side=False)
    assert cmd.heading[0] < 0 and cmd.speed[0] < 1.0             # one side only: it slows or stops instead


def test_a_turn_that_would_make_a_new_conflict_is_rejected():
    robots = [robot("a", (0.0, 0.0), 0), robot("b", (3.0, 0.0), 180), robot("c", (0.0, -3.0), 0, priority=5)]
    c = (1.2 * math.cos(math.radians(-30)), 1.2 * math.sin(math.radians(-30)))   # on a's 30 deg right turn
    pos, vel = [(0, 0), (3, 0), c], [(1, 0), (-1, 0), (0, 0)]
    cmd, flags = one_step(robots, pos, vel, [(0, 1)])
    assert flags[0] == TURN
    assert cmd.heading[0] == pytest.approx(math.radians(-60))    # the next angle to the same side
    cmd, _ = one_step(robots, pos, vel, [(0, 1)], turn_steps=1)
    assert cmd.heading[0] == pytest.approx(math.radians(30))     # only 30 deg allowed: the other side
    free, _ = one_step(robots[:2], pos[:2], vel[:2], [(0, 1)])
    assert free.heading[0] == pytest.approx(math.radians(-30))   # without c: the thesis's turn
