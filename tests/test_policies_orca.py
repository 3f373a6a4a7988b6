"""`orca` through pyrvo, and our numpy ORCA core held to RVO2's own half-planes."""
from __future__ import annotations

import math

import numpy as np
import pyrvo
import pytest

from collision_course import Simulation
from collision_course.policies.orca import wall_polygons
from conftest import make, scenario_dict
from reference import orca as reference


def swap(n=4, radius=3.0, kind="orca", **options):
    robots = []
    for k in range(n):
        a = 2 * math.pi * k / n + 0.1
        p = [radius * math.cos(a), radius * math.sin(a)]
        robots.append({"id": f"r{k}", "position": p, "heading": math.degrees(a) + 180, "speed": 1.0,
                       "radius": 0.3, "goal": [-p[0], -p[1]]})
    doc = scenario_dict(robots=robots, avoidance={"kind": kind, **options},
                        world={"bounds": [-5, -5, 5, 5], "dt": 0.1, "duration": 20})
    return Simulation(make(doc)).run()


def contacts(sim):
    return [e for e in sim.events if e["type"] == "contact"]


def test_orca_through_pyrvo_swaps_without_contact():
    sim = swap(kind="orca")
    assert not contacts(sim)
    assert len([e for e in sim.events if e["type"] == "goal_reached"]) == 4
    passive = swap(kind="none")
    assert contacts(passive)                       # the swap is a real conflict


def test_orca_is_deterministic_per_seed():
    a = swap(kind="orca").state()["pos"]
    b = swap(kind="orca").state()["pos"]
    assert np.array_equal(a, b)


def test_our_halfplanes_are_rvo2s():
    """Random pairs, overlapping ones included: n and b equal pyrvo's ORCA line for agent 0."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        dt, tau = 0.1, 3.0
        sim = pyrvo.RVOSimulator(dt, 50.0, 10, tau, 1.0, 0.5, 5.0)
        p = rng.uniform(-2, 2, (2, 2))
        v = rng.uniform(-1, 1, (2, 2))
        r = rng.uniform(0.2, 0.8, 2)
        for k in range(2):
            sim.add_agent(p[k].tolist())
            sim.set_agent_radius(k, float(r[k]))
            sim.set_agent_velocity(k, v[k].tolist())
            sim.set_agent_pref_velocity(k, [0.0, 0.0])
        sim.do_step()
        direction, point = (np.array(x) for x in sim.get_agent_orca_line(0, 0))
        n_ref = np.array([-direction[1], direction[0]])
        n, b = reference.pair_halfplanes((p[1] - p[0])[None], (v[0] - v[1])[None], np.array([r.sum()]),
                                           v[0][None], np.array([0.5]), tau, dt)
        assert n[0] == pytest.approx(n_ref, abs=1e-4)
        assert b[0] == pytest.approx(float(n_ref @ point), abs=1e-4)


def test_batched_program_is_optimal_against_a_grid():
    rng = np.random.default_rng(1)
    M, K = 300, 7
    target = rng.uniform(-0.7, 0.7, (M, 2))
    ang = rng.uniform(0, 2 * np.pi, (M, K))
    N = np.stack((np.cos(ang), np.sin(ang)), -1)
    B = (N * target[:, None]).sum(-1) - rng.uniform(0, 0.3, (M, K))     # feasible by construction
    mask = rng.uniform(size=(M, K)) < 0.8
    vpref = rng.uniform(-2, 2, (M, 2))
    velocity, ok = reference.best(vpref, np.ones(M), N, B, mask)
    assert ok.all()
    g = np.linspace(-1, 1, 161)
    grid = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    grid = grid[np.hypot(*grid.T) <= 1]
    for m in range(60):
        feasible = np.all((grid @ N[m].T >= B[m] - 1e-9) | ~mask[m], axis=1)
        best = ((grid[feasible] - vpref[m]) ** 2).sum(1).min()
        assert ((velocity[m] - vpref[m]) ** 2).sum() <= best + 1e-9
        assert np.all((N[m] @ velocity[m] >= B[m] - 1e-6) | ~mask[m])


def test_walls_become_rvo2_obstacles():
    doc = scenario_dict(walls=[{"kind": "segment", "points": [[0, -1], [0, 1]], "thickness": 0.2},
                               {"kind": "polygon", "points": [[5, 5], [6, 5], [6, 6]], "thickness": 0.2}])
    rect, tri = wall_polygons(make(doc))
    assert rect.shape == (4, 2) and tri.shape == (3, 2)
    assert rect[:, 0].min() == pytest.approx(-0.1) and rect[:, 1].max() == pytest.approx(1.1)
    x, y = tri[:, 0], tri[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0.5   # CCW and grown


@pytest.mark.parametrize("kind", ["orca", "priority_orca"])
def test_robot_slides_past_a_wall_in_its_way(kind):
    doc = scenario_dict(robots=[{"id": "a", "position": [-3.0, 1.5], "heading": 0, "speed": 1.0, "radius": 0.2,
                                 "goal": [3.0, -1.5]}],
                        walls=[{"id": "w", "kind": "segment", "points": [[-1.0, 0.0], [1.0, 0.0]], "thickness": 0.1}],
                        avoidance={"kind": kind}, world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 15})
    sim = Simulation(make(doc)).run()
    assert not contacts(sim)
    assert [e["robot"] for e in sim.events if e["type"] == "goal_reached"] == ["a"]
    doc["avoidance"] = {"kind": "none"}
    assert [e for e in Simulation(make(doc)).run().events if e["type"] == "contact" and e["b"] == "wall"]
