"""Static geometry against closed forms, and wall warnings in the event log."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course import Simulation
from collision_course.sim.walls import Walls
from conftest import make, scenario_dict


def walls_of(*walls):
    return Walls.from_scenario(make(scenario_dict(walls=list(walls))))


DOOR = {"id": "door", "kind": "segment", "points": [[0, -2], [0, 2]], "thickness": 0.2}
BOX = {"id": "box", "kind": "polygon", "points": [[4, 4], [4, 6], [6, 6], [6, 4]]}   # clockwise on purpose


def test_head_on_into_a_thick_segment():
    w = walls_of(DOOR)
    t = w.time_to_contact(np.array([[-3.0, 0.5]]), np.array([[1.0, 0.0]]), np.array([0.2]), np.array([0]))
    assert t[0] == pytest.approx(3.0 - 0.1 - 0.2)


def test_past_the_end_hits_the_end_cap():
    w = walls_of(DOOR)
    # passes 0.25 beyond the end (0, 2): touches the end disc of radius 0.1 + 0.2 at x = -sqrt(.3^2-.25^2)
    t = w.time_to_contact(np.array([[-3.0, 2.25]]), np.array([[1.0, 0.0]]), np.array([0.2]), np.array([0]))
    assert t[0] == pytest.approx(3.0 - np.sqrt(0.3 ** 2 - 0.25 ** 2))
    miss = w.time_to_contact(np.array([[-3.0, 2.31]]), np.array([[1.0, 0.0]]), np.array([0.2]), np.array([0]))
    assert np.isinf(miss[0])


def test_moving_away_or_parallel_never_touches():
    w = walls_of(DOOR)
    t = w.time_to_contact(np.array([[-3.0, 0.0], [-1.0, -5.0]]), np.array([[-1.0, 0.0], [0.0, 0.0]]),
                          np.array([0.2, 0.2]), np.array([0, 0]))
    assert np.isinf(t).all()


def test_polygon_orientation_and_nearest_face():
    w = walls_of(BOX)
    assert w.n_segments == 4
    body, wall, gap, normal, _ = w.nearest(np.array([[3.0, 5.0]]), np.array([0.25]), 5.0)
    assert list(body) == [0] and list(wall) == [0]
    assert gap[0] == pytest.approx(0.75)
    assert normal[0] == pytest.approx([-1.0, 0.0])


@settings(max_examples=60, deadline=None)
@given(st.floats(-4, 4), st.floats(-4, 4), st.floats(-2, 2), st.floats(-2, 2), st.floats(0.05, 0.5))
def test_time_to_contact_agrees_with_sampled_distances(x, y, vx, vy, r):
    """The first touch time matches a fine sampling of the true distance to the capsule."""
    w = walls_of(DOOR)
    p, v = np.array([[x, y]]), np.array([[vx, vy]])
    t = w.time_to_contact(p, v, np.array([r]), np.array([0]))[0]
    ts = np.linspace(0, 5, 5001)
    path = p + ts[:, None] * v
    _, gap, _ = w.closest(path, np.zeros(len(ts), np.int64))
    touching = np.flatnonzero(gap - r <= 0)
    if len(touching) == 0:
        assert t > 5 - 1e-3 or np.isinf(t)
    else:
        assert abs(t - ts[touching[0]]) <= 1.5e-3


def test_broad_phase_finds_only_nearby_segments():
    w = walls_of(DOOR, BOX)
    body, seg = w.candidates(np.array([[-1.0, 0.0], [20.0, 20.0]]), 1.5)
    assert set(body.tolist()) == {0} and 0 in seg.tolist()


def test_wall_warning_events_name_the_wall():
    doc = scenario_dict(robots=[{"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2}],
                        walls=[DOOR], predictor={"kind": "cpa", "horizon": 3.0})
    sim = Simulation(make(doc)).run()
    warn = [e for e in sim.events if e["type"] == "warning" and e["b"] == "wall"]
    assert len(warn) == 1 and warn[0]["wall"] == "door" and warn[0]["ttc"] == pytest.approx(2.7)
    touch = [e for e in sim.events if e["type"] == "contact" and e["b"] == "wall"]
    assert touch and touch[0]["wall"] == "door" and touch[0]["t"] >= warn[0]["t"] + 2.7 - 1e-9


def test_predictor_none_warns_of_nothing():
    doc = scenario_dict(robots=[{"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2}],
                        walls=[DOOR], predictor={"kind": "none"})
    sim = Simulation(make(doc)).run()
    assert not [e for e in sim.events if e["type"] == "warning"]


def test_the_arena_sides_are_walls_only_when_asked_and_where_the_world_has_them():
    doc = scenario_dict(walls=[DOOR])
    plain, sided = Walls.from_scenario(make(doc)), Walls.from_scenario(make(doc), bounds=True)
    assert plain.names == ("door",)
    assert sided.names == ("bounds",) * 4 + ("door",) and sided.n_segments == 5
    xmin, ymin, xmax, ymax = doc["world"]["bounds"]
    # a body 0.1 m inside the right edge: 0.1 m minus its radius from the "bounds" side
    body, wall, gap, _, _ = sided.nearest(np.array([[xmax - 0.1, 0.0]]), np.array([0.05]), 0.5)
    assert [sided.names[w] for w in wall] == ["bounds"] and gap[0] == pytest.approx(0.05)
    doc["world"]["boundary"] = "open"
    assert Walls.from_scenario(make(doc), bounds=True).names == ("door",)
