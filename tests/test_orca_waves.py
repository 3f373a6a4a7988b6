"""priority_orca's compiled solver (orca_core.solve_waves) against the numpy loop it replaced.

The oracle (tests/reference/orca.py: solve) is the former body of PriorityORCA._solve and _program: wave by wave, every
wave's half-planes built and packed as arrays, the batched program solved, and every retry
pass (halved horizons, stopped robots) made again from scratch. The kernel must give the
same velocities, stopped set and horizons, bit for bit (signed zeros included).
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.policies import orca_core
from collision_course.policies._orca_waves_kernel import _waves as waves_kernel
from collision_course.policies.priority_orca import responsibility
from reference.orca import solve as numpy_solve
from reference.orca import waves as numpy_waves


def crowd(seed, nr, n_obst, side, levels, done_share, walls, any_higher=False):
    """The preamble of PriorityORCA._solve on a random crowd: symmetric nearest-neighbour pairs."""
    rng = np.random.default_rng(seed)
    n = nr + n_obst
    pos = rng.uniform(0, side, (n, 2))
    vel = rng.uniform(-1.5, 1.5, (n, 2))
    radius = rng.uniform(0.15, 0.35, n)
    priority = np.r_[rng.integers(0, levels, nr).astype(float), np.full(n_obst, np.inf)]
    done = rng.uniform(size=nr) < done_share
    d = np.hypot(*(pos[:nr, None] - pos[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    k = min(6, n - 1)
    near = np.argsort(d, axis=1, kind="stable")[:, :k]
    i = np.repeat(np.arange(nr), k)
    j = near.reshape(-1)
    keep = (d[i, j] < 3.0) & ~done[i]
    i, j = i[keep], j[keep]
    mirror = (j < nr) & ~done[np.minimum(j, nr - 1)]
    keys = np.unique(np.concatenate((i * n + j, j[mirror] * n + i[mirror])))
    i, j = keys // n, keys % n
    robot_j = j < nr
    jr = np.minimum(j, nr - 1)
    parked = robot_j & done[jr]
    free = ~robot_j | parked
    alpha0 = responsibility(priority[i], priority[j], free, "priority")
    higher = robot_j & ~free & (alpha0 == 1.0)
    if any_higher:                           # arbitrary edges: cycles, the kernel's fallback
        higher = robot_j & ~free & (rng.uniform(size=len(i)) < 0.5)
    rel_pos = pos[j] - pos[i]
    R = radius[i] + radius[j] + 0.05
    vel_i = vel[i]
    vel_j = np.where(parked[:, None], 0.0, vel[j])
    wo = rng.integers(0, nr, walls)
    ang = rng.uniform(0, 2 * np.pi, walls)
    wn = np.column_stack((np.cos(ang), np.sin(ang)))
    wn, wb = orca_core.wall_halfplanes(rng.uniform(-0.1, 1.0, walls), wn, 1.0, 0.05)
    vpref = rng.uniform(-1.5, 1.5, (nr, 2))
    vmax = np.maximum(rng.uniform(0.8, 1.6, nr), np.hypot(vpref[:, 0], vpref[:, 1]) * rng.uniform(0, 1.2, nr))
    return (i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j, (wo, wn, wb), vpref, vmax, done,
            3.0, 0.05, 0.05)


def solve(i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j, walls, vpref, vmax, done,
          tau, tau_min, dt):
    """orca_core.solve_waves on the reference's positional arguments, grouped as it takes them."""
    return orca_core.solve_waves(orca_core.OrcaPairs(i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j),
                                 orca_core.HalfPlanes(*walls), orca_core.OrcaRobots.of(vpref, vmax, done, tau_min),
                                 orca_core.Horizon(tau, dt))


def assert_same(got, want):
    for g, w in zip(got, want):
        assert g.dtype == w.dtype and g.shape == w.shape
        assert np.array_equal(g, w)
        assert np.array_equal(np.signbit(g), np.signbit(w))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), nr=st.integers(1, 60), n_obst=st.integers(0, 5),
       side=st.floats(2.0, 12.0), levels=st.integers(1, 4), done_share=st.floats(0, 0.3),
       walls=st.integers(0, 12))
def test_kernel_matches_the_numpy_waves(seed, nr, n_obst, side, levels, done_share, walls):
    args = crowd(seed, nr, n_obst, side, levels, done_share, walls)
    assert_same(solve(*args), numpy_solve(*args))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), nr=st.integers(2, 40))
def test_kernel_matches_with_cyclic_edges(seed, nr):
    """Edges that are not strict priorities may cycle: the kernel must fall back to full passes."""
    args = crowd(seed, nr, 0, 4.0, 1, 0.0, 3, any_higher=True)
    assert_same(solve(*args), numpy_solve(*args))


@pytest.mark.parametrize("side", [3.5, 8.0])
def test_crowded_programs_exercise_the_retries(side):
    """Crowds where horizons are halved and robots stopped. In the packed one nearly everyone
    is re-solved; in the looser one a retry changes a robot's velocity and only the chain of
    lower-priority robots behind it (not its neighbours' neighbours) must be solved again."""
    hit = np.zeros(2, bool)
    for seed in range(8):
        args = crowd(seed, 80, 3, side, 8, 0.05, 10)
        got = solve(*args)
        assert_same(got, numpy_solve(*args))
        hit |= [bool((got[2] < 3.0).any()), bool(got[1].any())]
    assert hit.all()


def _waves(i, j, edge, n):
    return waves_kernel(i.astype(np.int64), j.astype(np.int64), edge.astype(np.bool_), int(n))[0]


def test_waves_match_the_numpy_sweeps():
    rng = np.random.default_rng(4)
    for _ in range(20):
        n = int(rng.integers(1, 30))
        i, j = rng.integers(0, n, (2, 60))
        edge = (rng.uniform(size=60) < 0.3) & (i < j)      # acyclic: i < j
        assert np.array_equal(_waves(i, j, edge, n), numpy_waves(i, j, edge, n))
        edge = rng.uniform(size=60) < 0.3                  # may cycle: stops after n sweeps
        assert np.array_equal(_waves(i, j, edge, n), numpy_waves(i, j, edge, n))


def _numpy_neighbours(idx, n, done):
    nr, k = idx.shape
    i = np.repeat(np.arange(nr), k)
    j = idx.reshape(-1)
    keep = (j < n) & (j != i) & ~done[i]
    i, j = i[keep], j[keep].astype(np.int64)
    mirror = (j < nr) & ~done[np.minimum(j, nr - 1)]
    keys = np.unique(np.concatenate((i * n + j, j[mirror] * n + i[mirror])))
    return keys // n, keys % n


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), nr=st.integers(1, 50), n_obst=st.integers(0, 6), k=st.integers(2, 12),
       done_share=st.floats(0, 0.5))
def test_symmetric_pairs_match_the_numpy_union(seed, nr, n_obst, k, done_share):
    """The compiled neighbour pairs of priority_orca: the tree's answer (n where no neighbour),
    the robot itself dropped, mirrored between active robots, repeats removed, sorted."""
    from collision_course.policies._symmetric_pairs_kernel import symmetric_pairs
    rng = np.random.default_rng(seed)
    n = nr + n_obst
    idx = rng.integers(0, n + 1, (nr, k))                  # n: fewer than k within reach
    own = rng.uniform(size=nr) < 0.7
    idx[own, 0] = np.flatnonzero(own)                      # the robot itself, usually first
    done = rng.uniform(size=nr) < done_share
    got = symmetric_pairs(idx, n, done)
    want = _numpy_neighbours(idx, n, done)
    assert all(g.dtype == np.int64 and np.array_equal(g, w) for g, w in zip(got, want))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 200), k=st.integers(2, 14),
       layout=st.sampled_from(["uniform", "lattice", "clusters"]),
       reach=st.sampled_from([0.5, 1.0, 1.5, 2.0, 6.0, 1e3]))
def test_nearest_within_is_the_trees_answer_where_it_is_unambiguous(seed, n, k, layout, reach):
    """priority_orca's neighbour query: the k nearest bodies below `reach` as the cKDTree finds
    them, as sets, on every row not flagged as a tie at the k-th distance; lattices put many
    bodies at exactly equal distances and exactly at `reach`, clusters put some on one spot."""
    from scipy.spatial import cKDTree

    from collision_course.policies._nearest_kernel import nearest_within
    rng = np.random.default_rng(seed)
    if layout == "uniform":
        pos = rng.uniform(-20, 20, (n, 2))
    elif layout == "lattice":
        g = int(np.ceil(np.sqrt(n)))
        pos = np.stack(np.meshgrid(np.arange(g), np.arange(g)), -1).reshape(-1, 2)[:n] * rng.choice([0.5, 1.0, 1.5])
    else:
        pos = np.round(rng.uniform(-3, 3, (n, 2)), 1)
    pos = np.ascontiguousarray(pos, np.float64)
    nr, k = int(rng.integers(1, n + 1)), min(k, n)
    idx, tie = nearest_within(pos, nr, k, reach)
    want = np.asarray(cKDTree(pos).query(pos[:nr], k=k, distance_upper_bound=reach)[1]).reshape(nr, k)
    assert np.array_equal(np.sort(idx[~tie], axis=1), np.sort(want[~tie], axis=1))


def test_nearest_within_flags_a_tie_at_the_kth_distance():
    """The centre of a unit lattice: itself, then four bodies at distance 1; k = 3 keeps two of
    the four, which the tree chooses by its visiting order: the row is flagged, its corner
    rows (two at distance 1 for k = 3) are not."""
    from collision_course.policies._nearest_kernel import nearest_within
    pos = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), -1).reshape(-1, 2)
    centre, corner = 12, 0
    order = np.r_[centre, corner, np.delete(np.arange(25), [centre, corner])]
    idx, tie = nearest_within(np.ascontiguousarray(pos[order]), 2, 3, 10.0)
    assert tie.tolist() == [True, False]
    assert sorted(order[idx[1]]) == [0, 1, 5]
