"""priority_orca's compiled pair rules against their former numpy versions, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.policies._pair_rules_kernel import KeepRight, PairBodies, held_by_peers, keep_right_angles
from collision_course.sim.liveness import MOVING_SPEED
from reference import pair_rules as reference


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 80), st.integers(0, 10), st.floats(0.0, 90.0),
       st.floats(0.1, 4.0), st.floats(0.0, 90.0))
def test_pair_rules_are_the_numpy_ones(seed, nr, obstacles, head_on, dist, turn):
    rng = np.random.default_rng(seed)
    n = nr + obstacles
    side = float(rng.uniform(2, 15))
    pos = rng.uniform(-side, side, (n, 2))
    vel = rng.uniform(-1.5, 1.5, (n, 2)) * (rng.random((n, 1)) < 0.8)   # some stand still
    vel[rng.random(n) < 0.1] = 0.03                                     # just below "moving"
    vpref = rng.uniform(-1.5, 1.5, (nr, 2)) * (rng.random((nr, 1)) < 0.9)
    radius = rng.choice([0.2, 0.25, 0.5], size=n).astype(float)
    priority = np.r_[rng.integers(0, 3, nr).astype(float), np.full(obstacles, np.inf)]
    done = rng.random(nr) < 0.2
    m = int(rng.integers(0, 6 * n))
    i = rng.integers(0, nr, m).astype(np.int64)
    j = rng.integers(0, n, m).astype(np.int64)
    keep = i != j
    i, j = np.ascontiguousarray(i[keep]), np.ascontiguousarray(j[keep])
    margin = float(rng.choice([0.0, 0.05, 0.1]))
    goal = np.where(rng.random((nr, 1)) < 0.8, rng.uniform(-side, side, (nr, 2)), np.nan)   # some have none
    want = reference.keep_right(i, j, nr, pos, vel, vpref, radius, priority, done, margin, head_on, dist, turn, goal)
    bodies = PairBodies(i, j, pos, vel, radius, priority, done)
    got = keep_right_angles(bodies, vpref, margin,
                            KeepRight(float(-np.cos(np.radians(head_on))), dist, float(np.radians(turn))), MOVING_SPEED,
                            goal)
    assert np.array_equal(got, want)
    assert np.array_equal(held_by_peers(bodies, margin, MOVING_SPEED),
                          reference.held(i, j, nr, pos, vel, radius, priority, done, margin))
