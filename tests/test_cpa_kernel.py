"""The compiled cpa pass equals the numpy judgement (pair differences, screen, closed form)."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.predictors.base import ConstantVelocityPredictor
from collision_course.predictors.cpa import CPAPredictor


class _Obs:
    def __init__(self, pos, vel):
        self.pos, self.vel = pos, vel


class _Table:
    def __init__(self, radius):
        self.radius = radius


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 80), still=st.floats(0, 1), grid=st.booleans())
def test_kernel_equals_numpy_judgement(seed, n, still, grid):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-3, 3, (n, 2))
    if grid:                                   # exact ties: overlaps, parallel and head-on motion
        pos = np.round(pos * 2) / 2
    vel = rng.uniform(-1.5, 1.5, (n, 2))
    vel[rng.uniform(size=n) < still] = 0.0
    if grid:
        vel = np.round(vel)
    radius = rng.uniform(0.1, 0.6, n)
    i, j = np.triu_indices(n, 1)
    p = CPAPredictor.__new__(CPAPredictor)
    p.table = _Table(radius)
    obs = _Obs(pos, vel)
    got = p.judge_pairs(obs, i, j)
    want = ConstantVelocityPredictor.judge_pairs(p, obs, i, j)      # numpy: pair_difference + judge
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_kernel_times_known_pairs():
    pos = np.array([[0.0, 0.0], [3.0, 0.0], [0.1, 0.0], [0.0, 5.0]])
    vel = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    p = CPAPredictor.__new__(CPAPredictor)
    p.table = _Table(np.full(4, 0.5))
    keep, t = p.judge_pairs(_Obs(pos, vel), np.array([0, 0, 0]), np.array([1, 2, 3]))
    assert keep[0] and t[0] == 1.0                 # head-on: gap 2 m closing at 2 m/s
    assert keep[1] and t[1] == 0.0                 # overlapping now
    assert not keep[2] and np.isinf(t[2])          # moving apart


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 80), r=st.floats(0.2, 8.0), grid=st.booleans(),
       cached=st.booleans())
def test_fused_pass_warns_the_pairs_of_filter_then_judge(seed, n, r, grid, cached):
    """cpa's one pass over the candidate list = pairs_within, then judge, then the horizon."""
    from collision_course.sim.state import NeighbourCache, Observation

    rng = np.random.default_rng(seed)
    pos = rng.uniform(-5, 5, (n, 2))
    vel = rng.uniform(-1.5, 1.5, (n, 2))
    if grid:
        pos, vel = np.round(pos * 2) / 2, np.round(vel)
    radius = rng.uniform(0.1, 0.6, n)
    table = type("T", (), {"radius": radius, "n": n, "n_robots": int(rng.integers(1, n + 1))})()
    obs = Observation(0.0, 0, pos, vel, table, neighbours=NeighbourCache() if cached else None)
    p = CPAPredictor.__new__(CPAPredictor)
    p.table = table
    p.options = type("O", (), {"horizon": 2.0})()
    got = p.warned_pairs(obs, r)
    want = ConstantVelocityPredictor.warned_pairs(p, obs, r)
    assert all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(got, want))
