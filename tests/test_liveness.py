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


def _run(doc, policy="priority_orca", **options):
    from collision_course.scenario import scenario_from_data
    from collision_course.scenario.schema import PluginSpec
    from collision_course.sim.simulation import Simulation
    from collision_course.study.metrics import MetricsCollector
    sc = scenario_from_data(doc, "<test>")
    collector = MetricsCollector()
    sim = Simulation(sc, avoidance=PluginSpec(kind=policy, **options), listeners=[collector]).run()
    contacts = [e for e in sim.events if e["type"] == "contact"]
    return sim, contacts, collector.summary(sim)


def swap(count, ring, priority="equal", duration=30.0):
    b = ring + 2
    return {"name": "swap", "seed": 0, "world": {"bounds": [-b, -b, b, b], "dt": 0.1, "duration": duration},
            "generate": {"kind": "circle_swap", "count": count, "radius": ring, "robot_radius": 0.25,
                         "speed": 1.0, "priority": priority, "levels": 3},
            "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}


def test_perfectly_symmetric_swap_all_arrive_without_contact():
    """The case ORCA is known to jam: exact symmetry, equal priorities."""
    sim, contacts, m = _run(swap(12, 4.0))
    assert contacts == []                                   # robot-robot and robot-wall
    assert m["success"] is True and m["arrived"] == 12
    # the same swap with the keep-right rule and the deadlock break switched off jams
    _, _, jammed = _run(swap(12, 4.0), keep_right=0, deadlock_angle=0, detour=False)
    assert jammed["arrived"] < 12


def test_higher_priority_is_never_delayed_more_than_lower():
    sim, contacts, m = _run(swap(15, 5.0, priority="levels"))
    assert contacts == [] and m["success"] is True
    prio = sim.table.priority[: sim.nr]
    extra = np.array([m["per_robot"][r]["extra_time_ratio"] for r in sim.table.ids[: sim.nr]])
    by_level = [extra[prio == p].mean() for p in sorted(set(prio))]
    assert all(hi <= lo + 1e-9 for lo, hi in zip(by_level, by_level[1:])), by_level


def test_delays_are_ordered_by_priority_in_a_four_way_crossing():
    """crossing4 of tools/avoidance_matrix.py, seed 6, where levels 1-3 used to be delayed
    0.76 / 0.30 / 0.33 (the top level more than the middle one). Within the matrix's tolerance
    for noise (ORDER_TOLERANCE, 0.02, issue 23): since the bottleneck rules of 2026-12-18 it is
    0.53 / 0.239 / 0.258 (the shared pair and the held-off rule move a few robots' trips)."""
    doc = {"name": "crossing4", "seed": 6, "world": {"bounds": [-11, -11, 11, 11], "dt": 0.1, "duration": 30},
           "generate": {"kind": "crossing", "streams": 4, "angle": 90.0, "per_stream": 6, "spacing": 1.0,
                        "distance": 3.0, "robot_radius": 0.25, "jitter": 0.2, "priority": "levels"},
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    sim, contacts, m = _run(doc)
    assert contacts == [] and m["success"] is True
    prio = sim.table.priority[: sim.nr]
    extra = np.array([m["per_robot"][r]["extra_time_ratio"] for r in sim.table.ids[: sim.nr]])
    by_level = [extra[prio == p].mean() for p in sorted(set(prio))]
    assert all(hi <= lo + 0.02 for lo, hi in zip(by_level, by_level[1:])), by_level
    assert by_level[0] > by_level[-1] + 0.2, by_level                  # the top level clearly first


def test_parked_robots_make_way_for_the_last_of_opposing_corridor_flows():
    """Opposing flows in a walled corridor: the last robots meet the first ones, arrived on
    their goals; those step aside (the lowest priority of all). Parked for good, they once
    held one robot short of its goal to the end; since robots with room step off the way of a
    stopped one (PriorityORCA._clear_way) that robot gets round them, so the yield's own test
    is the door below, where the parked robot stands in the only way through."""
    doc = {"name": "corridor", "seed": 1, "world": {"bounds": [-10, -1.6, 10, 1.6], "dt": 0.1, "duration": 45},
           "generate": {"kind": "corridor", "per_side": 8, "lanes": 2, "spacing": 1.2, "margin": 0.5,
                        "jitter": 0.1, "robot_radius": 0.25, "side_walls": True},
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    sim, contacts, m = _run(doc)
    assert contacts == [] and m["success"] is True          # no wall contact either


DOOR = {"name": "door", "seed": 0, "world": {"bounds": [-5, -4, 5, 4], "dt": 0.1, "duration": 20},
        "walls": [{"id": "below", "kind": "segment", "points": [[0, -4], [0, -0.35]]},
                  {"id": "above", "kind": "segment", "points": [[0, 0.35], [0, 4]]}],
        "robots": [{"id": "keeper", "position": [0.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.25,
                    "goal": [0.0, 0.0]},
                   {"id": "walker", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.25,
                    "goal": [3.0, 0.0]}],
        "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}


def test_a_parked_robot_yields_its_cell_and_returns_to_its_goal():
    """A robot parked on its goal in the only door (0.7 m, robots 0.5 m wide) of a wall: the
    robot that must pass gets through, the parked one steps out of the door and comes back."""
    from collision_course.scenario import scenario_from_data
    from collision_course.sim.simulation import Simulation
    sim = Simulation(scenario_from_data(DOOR, "<test>"))
    farthest = 0.0
    while not sim.finished:
        sim.step()
        farthest = max(farthest, float(np.hypot(*sim.state()["pos"][0])))
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert [e["robot"] for e in sim.events if e["type"] == "goal_reached"] == ["keeper", "walker"]
    assert farthest > 0.4                                   # out of the walker's way
    keeper = sim.state()["pos"][0]
    assert np.hypot(*keeper) <= 0.25                        # back within its goal tolerance
    # parked for good, it holds the door shut
    _, contacts, m = _run(DOOR, parked="still")
    assert contacts == [] and m["per_robot"]["walker"]["time_to_goal"] is None


def test_the_symmetric_swap_that_jammed_in_lockstep_gets_through():
    """swap20_equal of tools/avoidance_matrix.py, seed 4: the ring's 20 robots slowed in lockstep,
    packed round the centre and stayed there (0 of 20 arrived) when a deadlocked robot followed
    a grid path straight back into the jam of moving robots instead of turning out of it."""
    doc = swap(20, 8.0, duration=40.0)
    doc["seed"] = 4
    doc["generate"]["random_phase"] = True
    sim, contacts, m = _run(doc)
    assert contacts == []
    assert m["success"] is True and m["arrived"] == 20
    assert m["stuck_at_end"] == 0


def test_an_obstacle_faster_than_every_robot_is_named_as_infeasible():
    doc = {"name": "fast", "seed": 0, "world": {"bounds": [-8, -8, 8, 8], "dt": 0.1, "duration": 6},
           "robots": [{"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.25,
                       "goal": [3.0, 0.0], "max_speed": 1.5}],
           "obstacles": [{"id": "cart", "position": [0.0, -7.5], "heading": 90, "speed": 2.5, "radius": 0.4},
                         {"id": "slow", "position": [6.0, 6.0], "heading": 0, "speed": 0.5, "radius": 0.3}],
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    _, _, m = _run(doc, "none")
    assert m["infeasible_obstacles"] == ["cart"]
    # the cart meets the passive robot head-on at t = 3 s: that contact is the infeasible kind
    assert m["infeasible_contacts"] == m["robot_contacts"] >= 1


def test_stuck_detector_judges_positions_and_distances_each_by_its_own_method():
    import pytest

    from collision_course.policies.deadlock import StuckDetector
    dt, n = 0.1, 2
    by_pos, by_dist = StuckDetector(n, dt, np.ones(n)), StuckDetector(n, dt, np.ones(n))
    goal = np.array([[20.0, 0.0], [20.0, 0.0]])
    wants, done = np.ones(n), np.zeros(n, bool)
    for k in range(int(DEADLOCK_WINDOW / dt) + 2):
        # robot 0 drives to its goal at nominal speed, robot 1 stands
        pos = np.array([[k * dt, 0.0], [0.0, 0.0]])
        a = by_pos.update_positions(pos, wants, done)
        b = by_dist.update_distances(np.hypot(*(goal - pos).T), wants, done)
    assert a.tolist() == b.tolist() == [False, True]
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        by_pos.update_positions(np.zeros(n), wants, done)
    with pytest.raises(ValueError, match=r"\(N,\)"):
        by_dist.update_distances(np.zeros((n, 2)), wants, done)
