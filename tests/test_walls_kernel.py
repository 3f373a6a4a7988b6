"""Walls.nearest's compiled all-pairs path against its broad-phase path, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.sim.walls import FEW_SEGMENTS, Walls


def random_walls(rng, count: int) -> Walls:
    """`count` segments over a few walls, some thick, some of zero length, some sharing ends."""
    a = rng.uniform(-6, 6, (count, 2))
    b = a + rng.uniform(-4, 4, (count, 2)) * (rng.random((count, 1)) < 0.9)
    b[1::3] = a[(np.arange(1, count, 3) + 1) % count]            # shared ends (ties between segments)
    radius = rng.choice([0.0, 0.05, 0.2], size=count)
    n_walls = int(rng.integers(1, count + 1))
    wall = np.sort(rng.integers(0, n_walls, count)).astype(np.int64)
    wall = np.searchsorted(np.unique(wall), wall).astype(np.int64)
    names = tuple(f"w{k}" for k in range(int(wall.max()) + 1))
    return Walls(a, b, radius.astype(float), wall, names, tuple(np.empty((0, 2)) for _ in names))


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, FEW_SEGMENTS), st.integers(1, 200),
       st.sampled_from([0.0, 0.5, 3.0, 7.5, 100.0]))
def test_all_pairs_path_is_the_broad_phase(seed, count, n, reach):
    rng = np.random.default_rng(seed)
    walls = random_walls(rng, count)
    pos = rng.uniform(-9, 9, (n + 3, 2))
    pos[: n // 4] = walls.a[rng.integers(count, size=n // 4)]      # centres on segment ends
    radius = rng.choice([0.2, 0.25, 0.5], size=n + 3).astype(float)
    bodies = None if rng.random() < 0.5 else n
    m = len(pos) if bodies is None else bodies
    got = walls.nearest(pos, radius, reach, bodies)
    want = walls._nearest_broad(pos, radius, reach, m)
    assert len(got) == len(want) == 5
    for g, w in zip(got, want):
        assert g.dtype == w.dtype and g.shape == w.shape
        assert np.array_equal(g, w)
