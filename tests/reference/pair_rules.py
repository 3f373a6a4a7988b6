"""numpy references of policies/_pair_rules_kernel.py: priority_orca's keep-right turn and
held-by-peers rule over all pairs at once (tests/test_pair_rules_kernel.py)."""
from __future__ import annotations

import numpy as np

from collision_course.sim.liveness import MOVING_SPEED


def keep_right(i, j, nr, pos, vel, vpref, radius, priority, done, margin, head_on, dist, turn, goal):
    """_keep_right, in numpy over all pairs (goal: NaN rows for robots without one)."""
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
    counts = (priority[j] >= priority[i]) & ((j >= nr) | ~done[jr]) & ~((j >= nr) & done[i])
    to_goal = ((goal[i] - pos[i]) * u[i]).sum(-1)
    beyond = (along > to_goal) & (np.hypot(*(pos[j] - goal[i]).T) >= R)     # False for NaN
    hit = ((along > 0) & (lateral < 2 * R) & oncoming & closing & counts
           & (gap < dist) & (speed[i] > MOVING_SPEED) & ~beyond)
    strength = np.clip(1.0 - gap / dist, 0.0, 1.0)
    np.maximum.at(angle, i[hit], strength[hit] * np.radians(turn))
    return angle


def held(i, j, nr, pos, vel, radius, priority, done, margin):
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
