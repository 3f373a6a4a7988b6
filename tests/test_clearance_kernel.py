"""The compiled body_margin equals the numpy formulation it replaced, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.policies import clearance
from reference import clearance as reference


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 60), C=st.integers(1, 22),
       static=st.booleans(), clearance_m=st.floats(0, 0.5))
def test_kernel_margins_equal_numpy(seed, n, C, static, clearance_m):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-4, 4, (n, 2))
    vel = rng.uniform(-1.5, 1.5, (n, 2))
    vel[rng.uniform(size=n) < 0.2] = 0.0                       # some stand still
    radius = rng.uniform(0.1, 0.5, n)
    me = np.sort(rng.choice(n, size=rng.integers(1, n + 1), replace=False))
    m = len(me)
    pairs = [(r, o) for r in range(m) for o in range(n) if o != me[r] and rng.uniform() < 0.5]
    rows = np.array([p[0] for p in pairs], np.int64)
    other = np.array([p[1] for p in pairs], np.int64)
    perm = rng.permutation(len(rows))                          # any order
    rows, other = rows[perm], other[perm]
    V = rng.uniform(-1.5, 1.5, (m, C, 2))
    sh = 1.5 if static else None
    got = clearance.body_margin(pos, vel, radius, me, rows, other, V, 3.0, clearance_m, m, static_horizon=sh)
    want = reference.body_margin(pos, vel, radius, me, rows, other, V, 3.0, clearance_m, m, static_horizon=sh)
    assert np.array_equal(got, want)


def test_rows_without_pairs_stay_clear():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 9.0]])
    vel = np.zeros((3, 2))
    V = np.array([[[1.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]])
    got = clearance.body_margin(pos, vel, np.full(3, 0.2), np.array([0, 2]), np.array([0]), np.array([1]),
                                V, 3.0, 0.1, 2)
    assert got[0, 0] < 0 < got[0, 1] and np.isinf(got[1]).all()   # toward the body fails, away clears


def _within(pos, me, reach):
    """(row into me, body) for every other body within reach, by brute force."""
    d = pos[None, :, :] - pos[me][:, None, :]
    near = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] <= reach * reach
    near[np.arange(len(me)), me] = False
    rows, other = np.nonzero(near)
    return rows.astype(np.int64), other.astype(np.int64)


def test_neighbour_cache_adjacency_holds_every_body_within_reach_both_ways():
    from collision_course.sim.state import NeighbourCache

    rng = np.random.default_rng(5)
    cache = NeighbourCache()
    n, nr = 300, 250                                          # robots first, then obstacles
    pos = rng.uniform(0, 20, (n, 2))
    for step in range(6):
        pos = pos + rng.uniform(-0.1, 0.1, pos.shape)         # small moves: the list is reused
        me = np.sort(rng.choice(nr, 60, replace=False))
        reach = 2.0 + 0.2 * step
        start, nbr = cache.adjacency(pos, reach, nr)
        rows, other = _within(pos, me, reach)
        for k, b in enumerate(me):
            listed = set(nbr[start[b]:start[b + 1]].tolist())
            assert set(other[rows == k].tolist()) <= listed        # a superset, filtered by the caller
            assert b not in listed
    assert cache.builds < 6


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 60), C=st.integers(1, 22), clearance_m=st.floats(0, 0.5),
       reach=st.floats(0.5, 8.0), walls=st.booleans(), crowd=st.floats(0.5, 6.0), ties=st.booleans())
def test_first_clear_pass_picks_what_every_margin_would(seed, n, C, clearance_m, reach, walls, crowd, ties):
    """The compiled pick (candidates in order, early exits) equals first_clear over the full
    min(body_margin, wall) of every body within reach, and says when even the pick fails."""
    from collision_course.sim.state import NeighbourCache

    rng = np.random.default_rng(seed)
    pos = rng.uniform(-crowd, crowd, (n, 2))
    vel = rng.uniform(-1.5, 1.5, (n, 2))
    vel[rng.uniform(size=n) < 0.2] = 0.0                       # some stand still
    radius = rng.uniform(0.1, 0.5, n)
    nr = int(rng.integers(1, n + 1))
    me = np.sort(rng.choice(nr, size=rng.integers(1, nr + 1), replace=False))
    m = len(me)
    V = rng.uniform(-1.5, 1.5, (m, C, 2))
    if ties:                                                   # equal candidates: equal margins
        V[:, rng.integers(0, C, C)] = V[:, rng.integers(0, C, C)]
    wall = np.full((m, C), np.inf)
    if walls:
        hit = rng.uniform(size=(m, C)) < 0.3
        wall[hit] = rng.uniform(-0.5, 0.5, hit.sum())
    rows, other = _within(pos, me, reach)
    margin = np.minimum(clearance.body_margin(pos, vel, radius, me, rows, other, V, 3.0, clearance_m, m,
                                              static_horizon=1.5), wall)
    want = clearance.first_clear(margin)
    adjacency = NeighbourCache().adjacency(pos, reach, nr)
    pick, blocked = clearance.first_clear_against(pos, vel, radius, me, adjacency, reach, V, 3.0, clearance_m,
                                                  1.5, wall)
    assert np.array_equal(pick, want)
    assert np.array_equal(blocked, margin[np.arange(m), want] < 0)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 80), k=st.integers(0, 300),
       still=st.floats(0, 1), horizon=st.floats(0.05, 10))
def test_pair_closest_gap_compiled_equals_numpy(seed, n, k, still, horizon):
    """The release check's compiled pass gives closest_gap's numbers bit for bit, including
    pairs with no relative motion (vv = 0) and pairs already overlapping."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-5, 5, (n, 2))
    a, b = rng.integers(0, n, k), rng.integers(0, n, k)
    dv = rng.normal(0, 2, (k, 2))
    dv[rng.random(k) < still] = 0.0
    R = rng.uniform(0.1, 1.5, k)
    expect = clearance.closest_gap(pos[b] - pos[a], dv, R, horizon)
    from collision_course.policies._clearance_kernel import pair_gap_kernel
    got = pair_gap_kernel(np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1]), (a, b),
                          (np.ascontiguousarray(dv[:, 0]), np.ascontiguousarray(dv[:, 1])), R, horizon,
                          np.empty(k))
    assert np.array_equal(got, expect)
    assert np.array_equal(clearance.pair_closest_gap(pos, a, b, dv, R, horizon), expect)
