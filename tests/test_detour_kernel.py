"""The detour planner's compiled grid search against scipy, and the planner against its former
scipy / KD-tree version: same blocked cells, distances, predecessors and paths, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from collision_course.policies._detour_kernel import Grid, block_discs, grid_dijkstra
from collision_course.policies.detour import DetourPlanner
from collision_course.sim.kernel_types import Circles
from collision_course.sim.walls import Walls
from reference import detour as reference

grids = st.tuples(st.integers(2, 30), st.integers(2, 30), st.floats(0.0, 0.6), st.integers(0, 2**31 - 1),
                  st.sampled_from([0.2, 0.25, 0.1, 0.3, 1.0]))


@settings(max_examples=150, deadline=None)
@given(grids)
def test_grid_search_is_scipys_dijkstra(case):
    nx, ny, fill, seed, cell = case
    rng = np.random.default_rng(seed)
    free = rng.random(nx * ny) >= fill
    g = int(rng.integers(nx * ny))
    free[g] = True
    want_d, want_p = reference.scipy_search(free, nx, ny, cell, g)
    # every free cell a target: the whole search, every distance and predecessor
    d, p = grid_dijkstra(free, nx, ny, cell, g, np.flatnonzero(free))
    assert np.array_equal(d, want_d) and np.array_equal(p, want_p)
    # a few targets: stopped early, but every settled cell (and every target) as in the full search
    targets = rng.choice(np.flatnonzero(free), size=min(3, int(free.sum())), replace=False)
    d, p = grid_dijkstra(free, nx, ny, cell, g, targets)
    settled = np.isfinite(d)
    assert np.array_equal(d[targets], want_d[targets])
    assert np.array_equal(d[settled], want_d[settled]) and np.array_equal(p[settled], want_p[settled])


def test_empty_grid_ties_follow_scipy():
    """An empty grid is all ties (many equal-length paths): the predecessors still agree."""
    for nx, ny in ((40, 40), (57, 23), (2, 50)):
        free = np.ones(nx * ny, bool)
        for g in (0, nx * ny // 2 + nx // 3, nx * ny - 1):
            want_d, want_p = reference.scipy_search(free, nx, ny, 0.2, g)
            d, p = grid_dijkstra(free, nx, ny, 0.2, g, np.flatnonzero(free))
            assert np.array_equal(d, want_d) and np.array_equal(p, want_p)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 40))
def test_blocked_cells_are_the_ball_query(seed, bodies):
    rng = np.random.default_rng(seed)
    nx, ny, cell = int(rng.integers(5, 60)), int(rng.integers(5, 60)), float(rng.choice([0.2, 0.25, 0.13]))
    x0, y0 = float(rng.uniform(-10, 0)), float(rng.uniform(-10, 0))
    gx = x0 + (np.arange(nx) + 0.5) * cell
    gy = y0 + (np.arange(ny) + 0.5) * cell
    X, Y = np.meshgrid(gx, gy)
    centres = np.column_stack((X.ravel(), Y.ravel()))
    # bodies anywhere, some outside the grid, some with centres exactly on cell centres
    pos = np.column_stack((rng.uniform(x0 - 1, x0 + nx * cell + 1, bodies), rng.uniform(y0 - 1, y0 + ny * cell + 1, bodies)))
    pos[: bodies // 3] = centres[rng.integers(len(centres), size=bodies // 3)]
    reach = rng.choice([0.25, 0.5, 0.3 + 0.25, cell], size=bodies).astype(float)
    want = np.zeros(len(centres), bool)
    tree = cKDTree(centres)
    for k in range(bodies):
        want[tree.query_ball_point(pos[k], float(reach[k]))] = True
    got = np.zeros(len(centres), bool)
    block_discs(got, Grid(x0, y0, cell, nx, ny, gx, gy), Circles(pos[:, 0].copy(), pos[:, 1].copy(), reach))
    assert np.array_equal(got, want)


class _Walls:
    """A room's sides and one wall across part of it, as the planner sees walls."""

    def __init__(self, half: float):
        a = np.array([[-half, -half], [half, -half], [half, half], [-half, half], [-half / 2, -half]], float)
        b = np.array([[half, -half], [half, half], [-half, half], [-half, -half], [-half / 2, half / 3]], float)
        self.walls = Walls(a, b, np.full(5, 0.05), np.arange(5), tuple(f"w{k}" for k in range(5)),
                           tuple(np.vstack([a[k], b[k]]) for k in range(5)))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.2, 0.25]), st.booleans())
def test_plans_are_the_former_planners(seed, cell, walled):
    rng = np.random.default_rng(seed)
    half = float(rng.uniform(3, 8))
    walls = _Walls(half).walls if walled else Walls(np.empty((0, 2)), np.empty((0, 2)), np.empty(0),
                                                    np.empty(0, np.int64), (), ())
    n = int(rng.integers(5, 120))
    pos = rng.uniform(-half + 0.3, half - 0.3, (n, 2))
    goal = rng.uniform(-half + 0.3, half - 0.3, (n, 2))
    radius = rng.choice([0.2, 0.25, 0.5], size=n)
    still = np.flatnonzero(rng.random(n) < 0.6)
    bounds = (-half, -half, half, half)
    new, old = (P(bounds, walls, cell, 0.1, 2.0, 0.1) for P in (DetourPlanner, reference.FormerPlanner))
    for k in range(min(n, 12)):
        assert new.plan(k, pos, goal, radius, still) == old.plan(k, pos, goal, radius, still)
        assert new.paths.keys() == old.paths.keys() and new.until == old.until
        for key in new.paths:
            assert np.array_equal(new.paths[key], old.paths[key])


def test_nothing_standing_is_no_plan_as_before():
    """With no wall and no still body the planner answers at once; the former full search
    gave the same answer (no plan: every path is as short as on an empty grid)."""
    rng = np.random.default_rng(3)
    empty = Walls(np.empty((0, 2)), np.empty((0, 2)), np.empty(0), np.empty(0, np.int64), (), ())
    pos, goal = rng.uniform(-7, 7, (30, 2)), rng.uniform(-7, 7, (30, 2))
    radius = np.full(30, 0.25)
    new, old = (P((-8, -8, 8, 8), empty, 0.2, 0.1, 2.0, 0.1) for P in (DetourPlanner, reference.FormerPlanner))
    for k in range(30):
        assert new.plan(k, pos, goal, radius, np.array([k])) is False
        assert old.plan(k, pos, goal, radius, np.array([k])) is False


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.2, 0.25]), st.integers(0, 3))
def test_a_room_whose_only_obstacles_are_its_sides_is_no_plan_as_the_full_search(seed, cell, n_still):
    """The free cells of a room with nothing standing in it are one rectangle: the planner
    answers "no plan" without searching, as the former full search did; a few still bodies
    break the rectangle and the search runs (both compared with the former planner)."""
    from collision_course.policies.detour import _one_rectangle

    rng = np.random.default_rng(seed)
    half = float(rng.uniform(3, 8))
    a = np.array([[-half, -half], [half, -half], [half, half], [-half, half]], float)
    b = np.roll(a, -1, axis=0)
    room = Walls(a, b, np.full(4, 0.05), np.arange(4), tuple(f"w{k}" for k in range(4)),
                 tuple(np.vstack([a[k], b[k]]) for k in range(4)))
    n = 40
    pos = rng.uniform(-half + 0.3, half - 0.3, (n, 2))
    goal = rng.uniform(-half + 0.3, half - 0.3, (n, 2))
    radius = np.full(n, 0.25)
    still = np.arange(n - n_still, n)
    bounds = (-half, -half, half, half)
    new, old = (P(bounds, room, cell, 0.1, 2.0, 0.1) for P in (DetourPlanner, reference.FormerPlanner))
    assert _one_rectangle(~new._wall_blocked(0.35).reshape(new.ny, new.nx))
    for k in range(12):
        got = new.plan(k, pos, goal, radius, still)
        assert got == old.plan(k, pos, goal, radius, still)
        assert n_still or got is False
        assert new.paths.keys() == old.paths.keys() and new.until == old.until
        for key in new.paths:
            assert np.array_equal(new.paths[key], old.paths[key])


def test_one_rectangle():
    from collision_course.policies.detour import _one_rectangle

    grid = np.zeros((6, 7), bool)
    assert not _one_rectangle(grid)
    grid[1:4, 2:6] = True
    assert _one_rectangle(grid)
    grid[2, 3] = False
    assert not _one_rectangle(grid)
    grid[2, 3], grid[5, 0] = True, True
    assert not _one_rectangle(grid)


def test_a_goal_inside_a_still_bodys_margin_is_reached_by_the_free_cell_nearest_it():
    """A pillar (0.3 m) between a robot and its goal, the goal 0.62 m from the pillar's centre:
    inside the grid's clearance of it (0.25 + 0.1 + 0.3), so its own cell is blocked. The
    planner goes round the pillar to the free cell nearest the goal, then the goal."""
    empty = Walls(np.empty((0, 2)), np.empty((0, 2)), np.empty(0), np.empty(0, np.int64), (), ())
    pos = np.array([[-1.0, 0.0], [0.0, 0.0]])          # the robot, the pillar
    goal = np.array([[0.62, 0.0], [0.0, 0.0]])
    radius = np.array([0.25, 0.3])
    planner = DetourPlanner((-4, -4, 4, 4), empty, 0.1, 0.1, 2.0, 0.1)
    assert planner.plan(0, pos, goal, radius, np.array([1]))
    path = planner.paths[0]
    assert np.allclose(path[-1], goal[0])
    # the last grid cell is within the clearance of the goal, and the path keeps clear of the pillar
    assert np.hypot(*(path[-2] - goal[0])) <= 0.35 + 1e-9
    assert (np.hypot(path[:-1, 0], path[:-1, 1]) >= 0.3 + 0.35 - 0.1).all()
