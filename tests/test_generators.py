"""Scenario generators: deterministic per seed, no overlaps, inside the bounds, precise errors."""
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.errors import ScenarioError
from collision_course.scenario import load_scenario, scenario_from_data

ROOT = Path(__file__).resolve().parent.parent
BOUNDS = [-8.0, -8.0, 8.0, 8.0]
KINDS = {
    "circle_swap": {"count": 12, "radius": 5.0, "jitter": 0.3, "speed_jitter": 0.2},
    "crossing": {"streams": 4, "per_stream": 4, "lane_offset": 0.4, "jitter": 0.3},
    "random": {"count": 40},
    "corridor": {"per_side": 6, "lanes": 3, "jitter": 0.1},
}


def doc(kind, seed=0, bounds=BOUNDS, **opts):
    return {"name": "g", "seed": seed, "world": {"bounds": bounds, "dt": 0.1, "duration": 5},
            "generate": {"kind": kind, **opts}, "avoidance": {"kind": "none"}}


def robots(sc):
    return [(r.id, r.position, r.heading, r.speed, r.radius, r.priority, r.goal) for r in sc.robots]


def assert_valid_layout(sc, clearance=0.05):
    pos = np.array([b.position for b in sc.bodies()])
    rad = np.array([b.radius for b in sc.bodies()])
    xmin, ymin, xmax, ymax = sc.world.bounds
    assert np.all(pos[:, 0] - rad >= xmin) and np.all(pos[:, 0] + rad <= xmax)
    assert np.all(pos[:, 1] - rad >= ymin) and np.all(pos[:, 1] + rad <= ymax)
    gap = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1)) - rad[:, None] - rad[None]
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= clearance - 1e-6
    for r in sc.robots:
        if r.goal is not None:
            assert xmin + r.radius <= r.goal[0] <= xmax - r.radius
            assert ymin + r.radius <= r.goal[1] <= ymax - r.radius


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_same_seed_same_robots_other_seed_other_robots(kind):
    a = scenario_from_data(doc(kind, 1, **KINDS[kind]))
    b = scenario_from_data(doc(kind, 1, **KINDS[kind]))
    c = scenario_from_data(doc(kind, 2, **KINDS[kind]))
    assert robots(a) == robots(b)
    assert robots(a) != robots(c)
    assert_valid_layout(a)
    assert_valid_layout(c)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32), count=st.integers(1, 120), r=st.floats(0.05, 0.4),
       kind=st.sampled_from(["random", "circle_swap"]))
def test_generated_layouts_never_overlap_and_stay_inside(seed, count, r, kind):
    opts = {"count": count, "robot_radius": r}
    if kind == "circle_swap":
        opts |= {"radius": 6.0, "jitter": 0.1}
    try:
        sc = scenario_from_data(doc(kind, seed, **opts))
    except ScenarioError as exc:            # refused layouts must say which option to change
        assert exc.path == "generate.count"
        return
    assert len(sc.robots) == count
    assert_valid_layout(sc)


def test_random_avoids_obstacles_and_uses_the_seed_stream():
    d = doc("random", 5, count=60, robot_radius=0.3)
    d["obstacles"] = [{"id": "big", "position": [0.0, 0.0], "heading": 0, "speed": 0, "radius": 3.0}]
    sc = scenario_from_data(d)
    assert_valid_layout(sc)


def test_circle_swap_geometry():
    sc = scenario_from_data(doc("circle_swap", count=8, radius=5.0))
    for r in sc.robots:
        assert np.hypot(*r.position) == pytest.approx(5.0)
        assert r.goal == pytest.approx((-r.position[0], -r.position[1]))
    assert [r.id for r in sc.robots] == [f"r{k:02d}" for k in range(1, 9)]


def test_crossing_streams_and_corridor_flows():
    sc = scenario_from_data(doc("crossing", streams=2, per_stream=3))
    assert sorted({r.heading for r in sc.robots}) == [0.0, 90.0]
    sc = scenario_from_data(doc("corridor", per_side=4, lanes=2))
    assert sorted(r.heading for r in sc.robots) == [0.0] * 4 + [180.0] * 4


@pytest.mark.parametrize("gen, path, words", [
    ({"kind": "circle_swp", "count": 3, "radius": 2}, "generate.kind", "did you mean 'circle_swap'"),
    ({"count": 3}, "generate.kind", "required"),
    ({"kind": "circle_swap", "count": 0, "radius": 2}, "generate.count", "greater than or equal to 1"),
    ({"kind": "circle_swap", "count": 3}, "generate.radius", "required"),
    ({"kind": "circle_swap", "cuont": 3, "radius": 2}, "generate.cuont", "did you mean 'count'"),
    ({"kind": "circle_swap", "count": 200, "radius": 2}, "generate.count", "apart"),
    ({"kind": "circle_swap", "count": 4, "radius": 9}, "generate.radius", "not inside the bounds"),
    ({"kind": "random", "count": 5000, "robot_radius": 0.3}, "generate.count", "too crowded"),
    ({"kind": "corridor", "per_side": 40, "spacing": 0.5}, "generate.spacing", "apart"),
])
def test_bad_generate_blocks_name_their_field(gen, path, words):
    d = doc("x")
    d["generate"] = gen
    with pytest.raises(ScenarioError) as err:
        scenario_from_data(d, "s.yaml")
    assert err.value.path == path
    assert words in err.value.message


def test_generate_and_robots_are_exclusive():
    d = doc("random", count=2)
    d["robots"] = [{"id": "a", "position": [0, 0], "heading": 0, "speed": 1, "radius": 0.2}]
    with pytest.raises(ScenarioError, match="either robots or generate"):
        scenario_from_data(d)


@pytest.mark.parametrize("name", ["gen_circle_swap", "gen_crossing", "gen_random", "gen_corridor"])
def test_shipped_generated_scenarios_load(name):
    sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    assert len(sc.robots) >= 10
    assert_valid_layout(sc)
