"""The compiled neighbour-list passes give the numpy ones' pairs, in the same order; and the
shipped scenarios give their stored bytes with every compiled path forced on."""
from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from collision_course.policies import clearance
from collision_course.sim import state
from collision_course.sim._neighbour_kernel import adjacency, filter_pairs, sorted_pairs
from collision_course.study.recording import TrajectoryLog
from conftest import ROOT, SCENARIOS

sys.path.insert(0, str(ROOT / "tools"))
import golden  # noqa: E402


def _world(seed, n, grid):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 10, (n, 2))
    return rng, (np.round(pos) if grid else pos)      # grid: exact distances on the radius


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 120), robots=st.floats(0, 1), r=st.floats(0.1, 6.0),
       grid=st.booleans())
def test_sorted_pairs_equal_the_lexsort(seed, n, robots, r, grid):
    rng, pos = _world(seed, n, grid)
    nr = int(robots * n)
    pairs = cKDTree(pos).query_pairs(r, output_type="ndarray").astype(np.int64)
    pairs = pairs[rng.permutation(len(pairs))]                 # any order, either way round
    swap = rng.uniform(size=len(pairs)) < 0.5
    pairs[swap] = pairs[swap][:, ::-1]
    want = np.sort(pairs, axis=1)
    want = want[want[:, 0] < nr]
    want = want[np.lexsort((want[:, 1], want[:, 0]))]
    i, j = sorted_pairs(np.ascontiguousarray(pairs), nr, n)
    assert np.array_equal(i, want[:, 0]) and np.array_equal(j, want[:, 1])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 120), r=st.floats(0.1, 6.0), grid=st.booleans())
def test_filter_and_adjacency_equal_numpy(seed, n, r, grid):
    rng, pos = _world(seed, n, grid)
    i, j = np.triu_indices(n, 1)
    i, j = i.astype(np.int64), j.astype(np.int64)
    x, y = pos[:, 0].copy(), pos[:, 1].copy()
    dx, dy = x[j] - x[i], y[j] - y[i]
    near = dx * dx + dy * dy <= r * r
    gi, gj = filter_pairs(x, y, i, j, r * r)
    assert np.array_equal(gi, i[near]) and np.array_equal(gj, j[near])
    rows = np.column_stack((gi, gj))
    swap = rng.uniform(size=len(rows)) < 0.5                     # either way round
    rows[swap] = rows[swap][:, ::-1]
    start, nbr = adjacency(np.ascontiguousarray(rows), n, n)
    for b in range(n):
        want = sorted(gj[gi == b].tolist() + gi[gj == b].tolist())
        assert sorted(nbr[start[b]:start[b + 1]].tolist()) == want


@pytest.mark.parametrize("compiled_from", [0, 10**9])
def test_neighbour_cache_gives_fresh_pairs_either_way(monkeypatch, compiled_from):
    monkeypatch.setattr(state, "COMPILED_FROM", compiled_from)
    rng = np.random.default_rng(3)
    cache = state.NeighbourCache()
    n, nr = 300, 250                                          # robots first, then obstacles
    pos = rng.uniform(0, 20, (n, 2))
    for step in range(6):
        pos = pos + rng.uniform(-0.1, 0.1, pos.shape)         # small moves: the list is reused
        r = 2.0 + 0.2 * step
        got = cache.pairs_within(pos, r, nr)
        want = state._robot_pairs(cKDTree(pos), r, nr)
        assert all(np.array_equal(a, b) for a, b in zip(got, want))
    assert cache.builds < 6


@pytest.mark.parametrize("compiled_from", [0, 10**9])
def test_smallest_gap_is_the_minimum_over_the_pairs_within(monkeypatch, compiled_from):
    monkeypatch.setattr(state, "COMPILED_FROM", compiled_from)
    rng = np.random.default_rng(8)
    n, nr = 200, 150
    pos = rng.uniform(0, 15, (n, 2))
    radius = rng.uniform(0.1, 0.4, n)
    cache = state.NeighbourCache()
    for r in (1.5, 0.9, 0.01):
        i, j = state._robot_pairs(cKDTree(pos), r, nr)
        want = float((np.hypot(*(pos[i] - pos[j]).T) - radius[i] - radius[j]).min()) if len(i) else None
        assert cache.smallest_gap(pos, radius, r, nr) == want


# Shipped scenarios of each compiled path: priority with walls and without, with sensing
# noise, generated crowds, priority_orca with walls, LOS.
FORCED = ["gen_corridor", "gen_random", "gen_crossing_noisy", "circle_swap_12", "corridor_flows",
          "thesis_ten_robots"]


@pytest.mark.parametrize("name", FORCED)
def test_compiled_paths_forced_on_give_the_same_bytes(tmp_path, monkeypatch, name):
    """Small runs take numpy paths; forced through the compiled ones they must not move a byte
    (both runs in this process: the claim is about one machine, whatever its CPU)."""
    numpy_paths = golden.fingerprint(SCENARIOS / f"{name}.yaml", tmp_path / "numpy")
    monkeypatch.setattr(state, "COMPILED_FROM", 0)
    monkeypatch.setattr(TrajectoryLog, "COMPILED_FROM", 0)
    monkeypatch.setattr(clearance, "PAIRS_COMPILED_FROM", 0)
    assert golden.fingerprint(SCENARIOS / f"{name}.yaml", tmp_path / "compiled") == numpy_paths
