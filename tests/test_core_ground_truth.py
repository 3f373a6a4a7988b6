"""Ground truth: pymunk's contacts against the closed form, tunnelling, ghost vs physical."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course import Simulation
from collision_course.predictors import contact_time
from conftest import make, scenario_dict


def two_bodies(p, v, r, contact="ghost", substeps=None, duration=6.0, dt=0.1):
    robots = []
    for k in range(2):
        speed = math.hypot(*v[k])
        heading = math.degrees(math.atan2(v[k][1], v[k][0]))
        robots.append({"id": "ab"[k], "position": list(p[k]), "heading": heading, "speed": speed,
                       "radius": r[k]})
    world = {"bounds": [-40, -40, 40, 40], "dt": dt, "duration": duration, "contact": contact}
    if substeps:
        world["substeps"] = substeps
    return make(scenario_dict(world=world, robots=robots, predictor={"kind": "none"}))


def contacts(sim, kind="contact"):
    return [e for e in sim.events if e["type"] == kind and e["b"] != "wall"]


coord = st.floats(-8, 8, allow_nan=False)
vel = st.floats(-4, 4, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(p=st.tuples(coord, coord, coord, coord), v=st.tuples(vel, vel, vel, vel),
       r=st.tuples(st.floats(0.1, 0.8), st.floats(0.1, 0.8)))
def test_contact_time_matches_closed_form(p, v, r):
    pa, pb = np.array(p[:2]), np.array(p[2:])
    va, vb = np.array(v[:2]), np.array(v[2:])
    R = r[0] + r[1]
    if np.linalg.norm(pb - pa) <= R * 1.01:
        return  # touching at start is refused by the loader
    sc = two_bodies([pa, pb], [va, vb], r)
    sim = Simulation(sc).run()
    expected = float(contact_time(pb - pa, vb - va, np.array(R)))
    found = contacts(sim)
    dt_sub = sim.world.dt_sub
    if expected > 6.0 - dt_sub:   # no touch within the run (or too close to its end)
        if expected == math.inf or expected > 6.0 + dt_sub:
            assert not found
        return
    r, w = pb - pa, vb - va
    miss = abs(r[0] * w[1] - r[1] * w[0]) / max(float(np.linalg.norm(w)), 1e-12)
    if abs(miss - R) < 1e-3:
        return  # grazing: the overlap may last less than a substep
    assert found, f"missed contact expected at t={expected}"
    t = found[0]["t"]
    assert expected - 1e-9 <= t <= expected + dt_sub + 1e-9


def test_no_tunnelling_at_20_m_per_s():
    sc = two_bodies([(-5, 0), (5, 0)], [(20, 0), (-20, 0)], (0.1, 0.1), contact="ghost", duration=1.0)
    sim = Simulation(sc)
    assert sim.world.dt_sub * 20 <= 0.25 * 0.1 + 1e-12
    sim.run()
    (c,) = contacts(sim)
    assert 0.245 - 1e-9 <= c["t"] <= 0.245 + sim.world.dt_sub + 1e-9


def test_one_substep_would_tunnel():
    """The substep rule is what catches the contact: with one substep it is missed."""
    sc = two_bodies([(-5, 0.0), (5.03, 0)], [(20, 0), (-20, 0)], (0.1, 0.1), substeps=1, duration=1.0)
    sim = Simulation(sc).run()
    assert contacts(sim) == []


def test_ghost_passes_through_physical_pushes():
    p, v, r = [(-3, 0), (3, 0)], [(1, 0), (-1, 0)], (0.3, 0.3)
    ghost = Simulation(two_bodies(p, v, r, "ghost", duration=6)).run()
    phys = Simulation(two_bodies(p, v, r, "physical", duration=6)).run()
    tg, tp = contacts(ghost)[0]["t"], contacts(phys)[0]["t"]
    assert abs(tg - tp) < 1e-9 and abs(tg - 2.7) <= ghost.world.dt_sub + 1e-9
    xg = ghost.state()["pos"][:, 0]
    xp = phys.state()["pos"][:, 0]
    assert xg[0] > 2.5 and xg[1] < -2.5                 # swapped sides
    assert xp[0] < xp[1]                                # never passed
    assert xp[1] - xp[0] > 0.6 - 0.05                   # pushed apart: at most slop overlap
    assert contacts(ghost, "contact_end") and not contacts(phys, "contact_end")


def test_walls_are_contacts_named_wall():
    sc = make(scenario_dict(robots=[{"id": "a", "position": [8, 0], "heading": 0, "speed": 2.0,
                                     "radius": 0.5}]))
    sim = Simulation(sc).run()
    walls = [e for e in sim.events if e["type"] == "contact" and e["b"] == "wall"]
    assert walls and walls[0]["wall"] == "bounds"
    assert abs(walls[0]["t"] - 0.75) <= sim.world.dt_sub + 1e-9
    assert sim.state()["pos"][0, 0] <= 9.5 + 0.05      # the wall held


def test_exception_inside_a_contact_callback_is_not_swallowed(monkeypatch):
    """cffi would print and drop it; the world re-raises it after the substep instead."""
    import pytest

    from collision_course.sim.world import World

    def boom(self, arbiter):
        raise KeyboardInterrupt

    monkeypatch.setattr(World, "_begin", boom)
    sim = Simulation(two_bodies([(-1, 0), (1, 0)], [(2, 0), (-2, 0)], (0.3, 0.3), duration=2.0))
    with pytest.raises(KeyboardInterrupt):
        sim.run()
