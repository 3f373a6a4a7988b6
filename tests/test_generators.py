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


def test_circle_swap_radius_range_draws_each_robots_radius_and_leaves_the_ring_as_it_was():
    """Mixed bodies on one ring (radius_range): radii within the range, new per seed, never
    overlapping; the positions, speeds and goals are the ring's without the option (the radii
    are drawn last)."""
    opts = {"count": 20, "radius": 6.0, "speed_jitter": 0.5, "random_phase": True, "robot_radius": 0.5}
    plain = scenario_from_data(doc("circle_swap", seed=3, **opts))
    mixed = scenario_from_data(doc("circle_swap", seed=3, radius_range=[0.15, 0.5], **opts))
    radii = np.array([r.radius for r in mixed.robots])
    assert np.all((radii >= 0.15) & (radii <= 0.5)) and len(set(radii.tolist())) == 20
    assert [(r.position, r.speed, r.goal) for r in mixed.robots] == [(r.position, r.speed, r.goal) for r in plain.robots]
    assert_valid_layout(mixed)
    other = scenario_from_data(doc("circle_swap", seed=4, radius_range=[0.15, 0.5], **opts))
    assert [r.radius for r in other.robots] != radii.tolist()
    with pytest.raises(ScenarioError, match="generate.count"):
        scenario_from_data(doc("circle_swap", count=40, radius=3.0, radius_range=[0.2, 0.5]))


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


@pytest.mark.parametrize("name", ["gen_circle_swap", "gen_crossing", "gen_random", "gen_corridor", "two_way_door"])
def test_shipped_generated_scenarios_load(name):
    sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    assert len(sc.robots) >= 10
    assert_valid_layout(sc)


# --- bottlenecks (issue 23): door, single_file, evacuation, t_junction, dead_end -------------
R = 0.25
BOTTLENECKS = {
    "door": ([-7, -4, 7, 4], {"door_width": 1.0, "per_side": [5, 15], "robot_radius": R,
                              "priority": "levels", "levels": 2}),
    "single_file": ([-9, -3, 9, 3], {"width": 0.9, "per_side": [3, 6], "robot_radius": R}),
    "single_file_bays": ([-9, -3, 9, 3], {"width": 0.9, "per_side": 5, "robot_radius": R, "side_rooms": True}),
    "evacuation": ([-10, -6, 10, 6], {"count": [30, 100], "room_length": 10, "room_width": 10,
                                      "outside_length": 8, "robot_radius": R}),
    "t_junction": ([-9, -6, 9, 6], {"per_arm": [4, 8], "arm_length": 8.5, "spacing": 0.9, "distance": 1.5,
                                    "jitter": 0.2, "robot_radius": R}),
    "dead_end": ([-7, -3, 7, 3], {"stub_width": 0.9, "robot_radius": R}),
}


def bottleneck(name, seed=0, **changes):
    bounds, opts = BOTTLENECKS[name]
    return scenario_from_data(doc(name.removesuffix("_bays"), seed, bounds, **(opts | changes)))


def capsule_gap(pts, wall):
    """Distance from each point to a segment wall's surface (the tests' own geometry)."""
    (ax, ay), (bx, by) = wall.points
    a, ab = np.array([ax, ay]), np.array([bx - ax, by - ay])
    s = np.clip(((pts - a) @ ab) / (ab @ ab), 0, 1)
    return np.hypot(*(pts - a - s[:, None] * ab).T) - wall.thickness / 2


def free_space(sc, r, cell=0.05):
    """Labelled grid of where a robot centre of radius r fits (off every wall, inside the bounds)."""
    from scipy import ndimage
    xmin, ymin, xmax, ymax = sc.world.bounds
    xs, ys = np.arange(xmin + r, xmax - r, cell), np.arange(ymin + r, ymax - r, cell)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack((gx.ravel(), gy.ravel()))
    ok = np.ones(len(pts), bool)
    for w in sc.walls:
        ok &= capsule_gap(pts, w) >= r
    labels, _ = ndimage.label(ok.reshape(gx.shape))
    return labels, (xmin + r, ymin + r), cell


def component(labels, origin, cell, p):
    i, j = int(round((p[0] - origin[0]) / cell)), int(round((p[1] - origin[1]) / cell))
    return labels[i, j]


@pytest.mark.parametrize("name", sorted(BOTTLENECKS))
def test_bottlenecks_are_feasible_every_goal_reachable(name):
    sc = bottleneck(name, 3)
    assert all(w.kind == "segment" for w in sc.walls) and len(sc.walls) >= 6
    assert_valid_layout(sc)
    pos = np.array([r.position for r in sc.robots])
    goal = np.array([r.goal for r in sc.robots])
    for w in sc.walls:                                  # nobody starts on or parks in a wall
        assert capsule_gap(pos, w).min() >= R + 0.05 - 1e-6
        assert capsule_gap(goal, w).min() >= R - 1e-6
    gap = np.hypot(*(goal[:, None] - goal[None]).transpose(2, 0, 1))
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= 2 * R                           # no two goals overlap: each can be held
    labels, origin, cell = free_space(sc, R + 0.01)     # a robot (and a hair) fits through every gap
    for p, g in zip(pos, goal):
        assert component(labels, origin, cell, p) == component(labels, origin, cell, g) > 0


@pytest.mark.parametrize("name", sorted(BOTTLENECKS))
def test_bottlenecks_are_the_same_per_seed_and_new_across_seeds(name):
    a, b, c = bottleneck(name, 5), bottleneck(name, 5), bottleneck(name, 6)
    assert robots(a) == robots(b) and a.walls == b.walls
    assert robots(a) != robots(c)


def test_counts_given_as_ranges_are_drawn_per_seed_within_them():
    counts = {len(bottleneck("door", s).robots) // 2 for s in range(12)}
    assert len(counts) > 3 and min(counts) >= 5 and max(counts) <= 15
    counts = {len(bottleneck("evacuation", s).robots) for s in range(6)}
    assert len(counts) > 1 and min(counts) >= 30 and max(counts) <= 100


def _opening(walls, axis):
    """Clear width of the one gap between the pieces of a straight wall along `axis` (0: x)."""
    ends = sorted(p[axis] for w in walls for p in w.points)
    t = walls[0].thickness
    inner = ends[1:-1]
    assert len(inner) == 2
    return inner[1] - inner[0] - t


@pytest.mark.parametrize("width", [1.0, 1.5, 2.0])
def test_door_is_as_wide_as_asked_and_every_robot_crosses_it(width):
    sc = bottleneck("door", 1, door_width=width)
    divider = [w for w in sc.walls if w.id.startswith("divider")]
    assert _opening(divider, 1) == pytest.approx(width)
    x = divider[0].points[0][0]
    for r in sc.robots:
        assert (r.position[0] - x) * (r.goal[0] - x) < 0          # bound for the other room
        assert abs(r.position[0] - x) >= 1.0 and abs(r.goal[0] - x) >= 1.0   # keep_clear of the door
    assert sorted({r.priority for r in sc.robots}) == [1.0, 2.0]


@pytest.mark.parametrize("bays", [False, True])
def test_single_file_is_as_wide_as_asked_with_bays_only_when_asked(bays):
    sc = bottleneck("single_file", 2, width=0.8, side_rooms=bays)
    south = next(w for w in sc.walls if w.id.startswith("corridor_south"))
    north = next(w for w in sc.walls if w.id.startswith("corridor_north"))
    assert north.points[0][1] - south.points[0][1] - south.thickness == pytest.approx(0.8)
    assert any(w.id.startswith("bay") for w in sc.walls) == bays
    xs = [p[0] for w in sc.walls if w.id.startswith("corridor") for p in w.points]
    for r in sc.robots:                                             # from one lobby to the other
        assert (r.position[0] < min(xs)) != (r.goal[0] < min(xs))
        assert r.position[0] < min(xs) or r.position[0] > max(xs)


def test_evacuation_empties_through_one_exit_to_spread_goals():
    sc = bottleneck("evacuation", 4, count=60, exit_width=1.0)
    exit_wall = [w for w in sc.walls if w.id.startswith("exit_wall")]
    assert _opening(exit_wall, 1) == pytest.approx(1.0)
    x = exit_wall[0].points[0][0]
    pos = np.array([r.position for r in sc.robots])
    goal = np.array([r.goal for r in sc.robots])
    assert len(pos) == 60 and np.all(pos[:, 0] < x) and np.all(goal[:, 0] > x + 1.5)
    # the robot nearest the exit gets the goal farthest beyond it
    gate = np.array([x, 0.0])
    near = np.argmin(np.hypot(*(pos - gate).T))
    assert np.hypot(*(goal[near] - gate)) == pytest.approx(np.hypot(*(goal - gate).T).max())


def test_t_junction_merges_two_streams_into_the_stem():
    sc = bottleneck("t_junction", 0)
    heads = sorted({r.heading for r in sc.robots})
    assert heads == [0.0, 180.0]
    stem = [w for w in sc.walls if w.id.startswith("stem")]
    assert abs(stem[1].points[0][0] - stem[0].points[0][0]) - stem[0].thickness == pytest.approx(1.2)
    bottom = min(p[1] for w in stem for p in w.points)
    for r in sc.robots:
        assert r.position[1] > max(p[1] for w in stem for p in w.points)   # in the arms
        assert r.goal[1] < bottom                                         # in the goal area
        assert (r.position[0] < 0) == (r.heading == 0.0)                   # each arm drives to the T


@pytest.mark.parametrize("seed", range(4))
def test_dead_end_parked_robot_stands_between_the_mouth_and_the_others_goal(seed):
    sc = bottleneck("dead_end", seed, parked=2)
    arriving, parked = sc.robots[0], sc.robots[1:]
    west = next(w for w in sc.walls if w.id == "dead_end_west")
    east = next(w for w in sc.walls if w.id == "dead_end_east")
    assert east.points[0][0] - west.points[0][0] - west.thickness == pytest.approx(0.9)
    mouth = min(west.points[0][1], west.points[1][1])
    for p in parked:
        assert p.goal == p.position                                      # at its own goal already
        assert p.position[0] == pytest.approx(arriving.goal[0])          # on the way in ...
        assert mouth < p.position[1] < arriving.goal[1]                   # ... in front of r01's goal
    assert arriving.position[1] < mouth                                   # r01 starts in the hallway
    sides = {np.sign(bottleneck("dead_end", s).robots[0].position[0] - bottleneck("dead_end", s).robots[0].goal[0])
             for s in range(8)}
    assert sides == {-1.0, 1.0}                                           # the seed picks the side


@pytest.mark.parametrize("name, changes, path, words", [
    ("door", {"door_width": 0.5}, "generate.door_width", "does not let a robot of diameter 0.5 m through"),
    ("door", {"per_side": 400}, "generate.per_side", "too crowded"),
    ("door", {"room_length": 9}, "generate.room_length", "does not fit inside the bounds"),
    ("door", {"dor_width": 1}, "generate.dor_width", "did you mean 'door_width'"),
    ("door", {"per_side": [5, 0]}, "generate.per_side", "or a range [lo, hi] of counts, drawn per seed, got [5, 0]"),
    ("door", {"per_side": "many"}, "generate.per_side", "expected a count (an integer from 1 to 20,000)"),
    ("single_file", {"width": 0.4}, "generate.width", "does not let a robot"),
    ("single_file_bays", {"length": 1.0}, "generate.length", "holds no bay"),
    ("evacuation", {"exit_width": 20}, "generate.exit_width", "does not fit a wall"),
    ("t_junction", {"per_arm": 30}, "generate.arm_length", "does not hold 30 robots"),
    ("dead_end", {"stub_depth": 0.6}, "generate.stub_depth", "does not hold 2 robots"),
    ("dead_end", {"stub_width": 0.5}, "generate.stub_width", "does not let a robot"),
])
def test_bad_bottleneck_options_name_their_field(name, changes, path, words):
    with pytest.raises(ScenarioError) as err:
        bottleneck(name, **changes)
    assert err.value.path == path
    assert words in err.value.message


def test_a_generated_wall_on_a_start_is_refused_naming_the_option():
    # a corridor whose side walls sit on its lanes: the wall check of every generator says so
    with pytest.raises(ScenarioError) as err:
        scenario_from_data(doc("corridor", 0, [-10, -0.28, 10, 0.28], per_side=2, lanes=1, side_walls=True,
                               robot_radius=0.25, spacing=1.0))
    assert err.value.path == "generate.lanes" and "from wall 'south_wall'" in err.value.message


def test_generated_bottleneck_validates_on_the_command_line(cli, tmp_path):
    import yaml
    bounds, opts = BOTTLENECKS["door"]
    path = tmp_path / "door.yaml"
    path.write_text(yaml.safe_dump(doc("door", 0, bounds, **opts)))
    code, out, _ = cli("validate", path)
    assert code == 0 and "ok" in out and "6 walls" in out


@pytest.mark.parametrize("carts", [1, 2])
def test_intersection_carts_never_meet_each_other(carts):
    """Carts never yield, so two that meet in the crossroads knock each other into the robots
    (seed 209 of the matrix did): at constant velocity no two come within two radii. (A third
    cart drives down the first one's street the other way, head on: the option says so.)"""
    from collision_course.scenario import scenario_from_data
    for seed in range(40):
        doc = {"name": "x", "seed": seed, "world": {"bounds": [-12, -12, 12, 12], "dt": 0.1, "duration": 30},
               "generate": {"kind": "intersection", "per_arm": 3, "robot_radius": 0.25, "carts": carts,
                            "cart_speed": 0.8, "jitter": 0.3}}
        sc = scenario_from_data(doc, "<test>")
        p = np.array([o.position for o in sc.obstacles], float)
        v = np.array([[np.cos(np.radians(o.heading)) * o.speed, np.sin(np.radians(o.heading)) * o.speed]
                      for o in sc.obstacles])
        r = np.array([o.radius for o in sc.obstacles])
        t = np.linspace(0.0, 30.0, 3001)
        for a in range(len(p)):
            for b in range(a + 1, len(p)):
                d = (p[a] - p[b])[None, :] + t[:, None] * (v[a] - v[b])[None, :]
                assert np.hypot(d[:, 0], d[:, 1]).min() > r[a] + r[b], (seed, a, b)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32), name=st.sampled_from(sorted(BOTTLENECKS)), n=st.integers(1, 40),
       width=st.floats(0.3, 2.5), r=st.floats(0.1, 0.4))
def test_bottleneck_layouts_are_feasible_or_refused_naming_an_option(seed, name, n, width, r):
    count, gap = {"door": ("per_side", "door_width"), "single_file": ("per_side", "width"),
                  "single_file_bays": ("per_side", "width"), "evacuation": ("count", "exit_width"),
                  "t_junction": ("per_arm", "stem_width"), "dead_end": ("parked", "stub_width")}[name]
    try:
        sc = bottleneck(name, seed, **{count: min(n, 5) if name == "dead_end" else n, gap: width, "robot_radius": r})
    except ScenarioError as exc:             # refused layouts must say which option to change
        assert exc.path.startswith("generate.") and exc.message
        return
    assert width > 2 * r                     # an opening no wider than a robot is never accepted
    assert_valid_layout(sc)
    pos = np.array([b.position for b in sc.robots])
    goal = np.array([b.goal for b in sc.robots])
    for w in sc.walls:
        assert capsule_gap(pos, w).min() >= r + 0.05 - 1e-6 and capsule_gap(goal, w).min() >= r - 1e-6
