"""`priority_orca`: responsibility split by priority, obstacles that never yield, deadlock breaking."""
from __future__ import annotations

import numpy as np
import pytest

from collision_course import Simulation, load_scenario
from collision_course.policies.priority_orca import responsibility
from collision_course.scenario.schema import PluginSpec
from conftest import SCENARIOS, make, scenario_dict


class Track:
    def __init__(self):
        self.pos = []

    def on_step(self, sim, rec):
        self.pos.append(rec.pos.copy())

    def on_finish(self, sim, complete):
        pass


def crossing(split="priority", p_hi=10, p_lo=1):
    doc = scenario_dict(robots=[{"id": "hi", "position": [-4.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.3,
                                 "priority": p_hi, "goal": [4.0, 0.0]},
                                {"id": "lo", "position": [0.0, -4.0], "heading": 90, "speed": 1.0, "radius": 0.3,
                                 "priority": p_lo, "goal": [0.0, 4.0]}],
                        avoidance={"kind": "priority_orca", "split": split},
                        world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 14})
    track = Track()
    sim = Simulation(make(doc), listeners=[track]).run()
    return sim, np.array(track.pos)


def deviation(path, k, axis):
    return float(np.abs(path[:, k, axis]).max())


def test_shares_follow_priority():
    share = responsibility(np.array([5.0, 1.0, 3.0, 3.0]), np.array([1.0, 5.0, 3.0, np.inf]),
                           np.array([False, False, False, True]), "priority")
    assert share.tolist() == [0.0, 1.0, 0.5, 1.0]
    assert responsibility(np.array([5.0]), np.array([1.0]), np.array([False]), "equal").tolist() == [0.5]


def test_lower_priority_robot_alone_clears_the_higher_ones_path():
    sim, path = crossing()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert deviation(path, 0, 1) < 1e-3             # 'hi' never left its straight line
    assert deviation(path, 1, 0) > 0.2              # 'lo' did all the avoiding
    hi_arrival = next(e["t"] for e in sim.events if e["type"] == "goal_reached" and e["robot"] == "hi")
    assert hi_arrival <= (8.0 - 0.3) / 1.0 * 1.02 + 0.1
    assert not [e for e in sim.events if e["type"] == "maneuver" and e["robot"] == "hi"]


def test_equal_split_makes_both_deviate():
    sim, path = crossing(split="equal")
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert deviation(path, 0, 1) > 0.05 and deviation(path, 1, 0) > 0.05


def test_swapped_priorities_swap_the_roles():
    sim, path = crossing(p_hi=1, p_lo=10)
    assert deviation(path, 1, 0) < 1e-3 and deviation(path, 0, 1) > 0.2


def test_robot_takes_all_of_it_against_a_non_cooperative_obstacle():
    doc = scenario_dict(robots=[{"id": "a", "position": [-4.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.3,
                                 "goal": [4.0, 0.0]}],
                        obstacles=[{"id": "cart", "position": [0.0, -4.0], "heading": 90, "speed": 1.0, "radius": 0.4}],
                        avoidance={"kind": "priority_orca"}, world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 12})
    sim = Simulation(make(doc)).run()
    assert not [e for e in sim.events if e["type"] == "contact" and e["b"] != "wall"]
    passive = Simulation(make(doc), avoidance=PluginSpec(kind="none")).run()
    assert [e for e in passive.events if e["type"] == "contact" and e["b"] != "wall"]


def test_deadlock_breaking_dissolves_the_symmetric_swap():
    sc = load_scenario(SCENARIOS / "circle_swap_12.yaml")
    sim = Simulation(sc, avoidance=PluginSpec(kind="priority_orca")).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert len([e for e in sim.events if e["type"] == "goal_reached"]) == 12
    # without the keep-right rule and the deadlock break, the same swap jams
    jammed = Simulation(sc, avoidance=PluginSpec(kind="priority_orca", deadlock_angle=0, keep_right=0)).run()
    assert len([e for e in jammed.events if e["type"] == "goal_reached"]) < 12


def test_flags_have_hysteresis():
    from collision_course.policies import SLOW, Command
    from collision_course.policies.flags import deviation_flags
    pref = Command(np.zeros(1), np.ones(1))
    done = np.zeros(1, bool)
    on = deviation_flags(Command(np.zeros(1), np.array([0.85])), pref, np.zeros(1, np.int8), done)
    assert on[0] == SLOW
    held = deviation_flags(Command(np.zeros(1), np.array([0.93])), pref, on, done)
    assert held[0] == SLOW                           # between the thresholds: no restore yet
    off = deviation_flags(Command(np.zeros(1), np.array([0.97])), pref, held, done)
    assert off[0] == 0
    fresh = deviation_flags(Command(np.zeros(1), np.array([0.93])), pref, np.zeros(1, np.int8), done)
    assert fresh[0] == 0                             # ...and not raised there either


class Fallbacks:
    """Counts the steps on which some robot's horizon was halved or some robot was stopped."""

    def __init__(self):
        self.shrunk = self.stopped = 0
        self.gap = np.inf

    def on_step(self, sim, rec):
        pol = sim.policy
        self.shrunk += bool((pol.tau < pol.options.time_horizon).any())
        self.stopped += bool(pol.stopped.any())
        d = np.hypot(*(rec.pos[:, None] - rec.pos[None]).transpose(2, 0, 1))
        r = sim.table.radius
        gap = d - r[:, None] - r[None]
        np.fill_diagonal(gap, np.inf)
        self.gap = min(self.gap, float(gap.min()))

    def on_finish(self, sim, complete):
        pass


def test_fifty_robot_swap_has_no_contact_although_the_programs_run_out_of_room():
    sc = load_scenario(SCENARIOS / "circle_swap_50.yaml")
    seen = Fallbacks()
    sim = Simulation(sc, avoidance=PluginSpec(kind="priority_orca"), listeners=[seen], keep_events=True).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert len([e for e in sim.events if e["type"] == "goal_reached"]) == 50
    # the horizon fallback was needed; since the keep-right rule turns the swap into a
    # roundabout, no robot has to stop any more (it took more than 5 stopped steps before)
    assert seen.shrunk > 20
    assert seen.gap > 0.04                                 # the 0.05 m margin held, at every step


def test_distinct_priorities_are_solved_highest_first_without_contact():
    sc = load_scenario(SCENARIOS / "gen_circle_swap.yaml")    # priority = index: 16 levels
    sim = Simulation(sc, avoidance=PluginSpec(kind="priority_orca")).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert len([e for e in sim.events if e["type"] == "goal_reached"]) == 16


def test_waves_follow_the_priority_chain():
    from collision_course.policies._orca_waves_kernel import _waves as kernel

    def _waves(i, j, edge, n):
        return kernel(i, j, edge, n)[0]
    # edges i <- j (j has higher priority): 0 -> 1 -> 2, 3 -> 2, 4 alone
    i = np.array([1, 2, 2])
    j = np.array([0, 1, 3])
    assert _waves(i, j, np.ones(3, bool), 5).tolist() == [0, 1, 2, 0, 0]
    assert _waves(i, j, np.array([True, False, True]), 5).tolist() == [0, 1, 1, 0, 0]


def test_first_substep_runs_at_the_old_velocity():
    """The planning assumption behind `lag`: a stop commanded now still moves v * dt / substeps."""
    from collision_course.sim.world import World
    doc = scenario_dict(robots=[{"id": "a", "position": [0.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.3,
                                 "goal": [5.0, 0.0]}], world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 1})
    world = World(make(doc), np.array([[1.0, 0.0]]))
    world.step(np.array([[1.0, 0.0]]), 0.0)
    p1 = world.state()[0][0]
    world.step(np.zeros((1, 2)), 0.1)
    assert world.state()[0][0][0] - p1[0] == pytest.approx(0.1 / world.substeps, rel=1e-9)


def test_robot_with_no_room_stops_and_its_neighbours_avoid_it():
    """m is closing on l and r from both sides inside the margin: its half of each pair asks it
    to move left and right at once, at any horizon. It stops; l and r take all of it."""
    robots = [{"id": "m", "position": [0.0, 0.0], "heading": 90, "speed": 0.2, "radius": 0.3, "goal": [0.0, 4.0]},
              {"id": "l", "position": [-0.66, 0.0], "heading": 0, "speed": 1.0, "radius": 0.3, "goal": [4.0, 0.0]},
              {"id": "r", "position": [0.66, 0.0], "heading": 180, "speed": 1.0, "radius": 0.3, "goal": [-4.0, 0.0]}]
    doc = scenario_dict(robots=robots, avoidance={"kind": "priority_orca"},
                        world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 30})
    sim = Simulation(make(doc))
    sim.step()
    assert sim.policy.stopped.tolist() == [True, False, False]
    assert sim.policy.tau[0] == pytest.approx(0.1)          # halved down to the control step first
    sim.run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert len([e for e in sim.events if e["type"] == "goal_reached"]) == 3
