"""priority_orca's compiled pair rules against their former numpy versions, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.policies._pair_rules_kernel import held_by_peers, keep_right_angles
from collision_course.sim.liveness import MOVING_SPEED


def numpy_keep_right(i, j, nr, pos, vel, vpref, radius, priority, done, margin, head_on, dist, turn):
    """_keep_right as it was, in numpy over all pairs."""
    angle = np.zeros(nr)
    speed = np.hypot(vpref[:, 0], vpref[:, 1])
    u = vpref / np.maximum(speed, 1e-12)[:, None]
    rel = pos[j] - pos[i]
    along = (rel * u[i]).sum(-1)
    lateral = np.abs(rel[:, 0] * u[i, 1] - rel[:, 1] * u[i, 0])
    R = radius[i] + radius[j] + margin
    gap = np.hypot(rel[:, 0], rel[:, 1]) - R
    jr = np.minimum(j, nr - 1)
    v_j = np.where(((j < nr) & done[jr])[:, None], 0.0, vel[j])
    s_j = np.hypot(v_j[:, 0], v_j[:, 1])
    oncoming = ((v_j * u[i]).sum(-1) < -np.cos(np.radians(head_on)) * s_j) | (s_j <= MOVING_SPEED)
    closing = ((v_j - vpref[i]) * rel).sum(-1) < 0
    counts = (priority[j] >= priority[i]) & ((j >= nr) | ~done[jr])
    hit = ((along > 0) & (lateral < 2 * R) & oncoming & closing & counts
           & (gap < dist) & (speed[i] > MOVING_SPEED))
    strength = np.clip(1.0 - gap / dist, 0.0, 1.0)
    np.maximum.at(angle, i[hit], strength[hit] * np.radians(turn))
    return angle


def numpy_held(i, j, nr, pos, vel, radius, priority, done, margin):
    """_held_by_peers as it was."""
    out = np.zeros(nr, bool)
    jr = np.minimum(j, nr - 1)
    gap = np.hypot(*(pos[j] - pos[i]).T) - radius[i] - radius[j] - margin
    robot = j < nr
    peer = robot & (done[jr] | (priority[j] <= priority[i]))
    still = ~robot & (np.hypot(*vel[j].T) <= MOVING_SPEED)
    near = (peer | still) & (gap < 1.0)
    out[i[near]] = True
    return out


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
    want = numpy_keep_right(i, j, nr, pos, vel, vpref, radius, priority, done, margin, head_on, dist, turn)
    got = keep_right_angles(i, j, nr, pos, vel, vpref, radius, priority, done, margin,
                            float(-np.cos(np.radians(head_on))), dist, float(np.radians(turn)), MOVING_SPEED)
    assert np.array_equal(got, want)
    assert np.array_equal(held_by_peers(i, j, nr, pos, vel, radius, priority, done, margin, MOVING_SPEED),
                          numpy_held(i, j, nr, pos, vel, radius, priority, done, margin))
