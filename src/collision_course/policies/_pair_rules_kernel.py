"""Compiled per-pair rules of priority_orca: keep-right and held-by-peers, one pass each.

Both rules look at every (robot, neighbour) pair of the step (about ten times the robots in
dense traffic); in numpy each is some 25 whole-array operations over them. Here each is one
loop over the pairs with the numpy version's operations in its
order (the same sums of two products, the same hypot, the same comparisons), so the answers
are the same bit for bit (tests/test_pair_rules_kernel.py checks them against the numpy
version on random crowds). The rules themselves are documented in priority_orca.py.

reference: tests/reference/pair_rules.py:keep_right, :held.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim.tolerances import NO_DIRECTION


class PairBodies(NamedTuple):
    """The (robot, neighbour) pairs of one step and the bodies they join, as both rules read
    them: the robots are bodies 0 .. nr - 1, nr = len(done)."""

    i: np.ndarray         # int64: the robot
    j: np.ndarray         # int64: the neighbouring body
    pos: np.ndarray       # float64 (n, 2)
    vel: np.ndarray       # float64 (n, 2)
    radius: np.ndarray    # float64 (n,)
    priority: np.ndarray  # float64 (n,): inf for obstacles
    done: np.ndarray      # bool (nr,): arrived robots


class KeepRight(NamedTuple):
    """The keep-right rule's settings, in the units the kernel compares."""

    cos_term: float       # -cos(head_on): how near opposite an oncoming body's heading must be
    reach: float          # m: keep_right_dist, the free gap within which the rule acts
    max_turn: float       # rad: radians(keep_right), the turn at zero gap


@njit(cache=True)
def keep_right_angles(bodies: PairBodies, vpref: np.ndarray, margin: float, rule: KeepRight,
                      moving: float, goal: np.ndarray) -> np.ndarray:
    """Angle (rad, >= 0) each robot turns its preferred velocity for an oncoming body ahead.

    `goal` (n_robots, 2), NaN for a robot without one: a body beyond a robot's goal (its centre
    further along the way than the goal, and clear of a robot standing on it) is not on its
    way, and the robot does not turn for it: turning for a pillar just past its goal, a robot
    circled its goal for 25 s (pillar_forest dev seed 1). A parked robot on its way home does
    not turn for an obstacle: ORCA slides it round one that stands, and turning for a pillar
    between it and its goal every other step, one slid to and fro along it (held-out
    pillar_forest seed 102). Robots still count for it: exempt from keeping right for them
    too, parked robots jammed doors (held-out door_3d, fresh door_2d)."""
    i, j, pos, vel, radius, priority, done = bodies
    cos_term, reach, max_turn = rule
    nr = len(done)
    angle = np.zeros(nr)
    speed = np.empty(nr)
    ux = np.empty(nr)
    uy = np.empty(nr)
    for r in range(nr):
        s = np.hypot(vpref[r, 0], vpref[r, 1])
        speed[r] = s
        d = max(s, NO_DIRECTION)
        ux[r] = vpref[r, 0] / d
        uy[r] = vpref[r, 1] / d
    for p in range(len(i)):
        a, b = i[p], j[p]
        if not speed[a] > moving:
            continue
        if b < nr and done[b]:
            continue                      # an arrived robot does not count
        if b >= nr and done[a]:
            continue                      # nor an obstacle for a parked robot going home
        if not priority[b] >= priority[a]:
            continue                      # lower priorities clear the path themselves
        rx = pos[b, 0] - pos[a, 0]
        ry = pos[b, 1] - pos[a, 1]
        along = rx * ux[a] + ry * uy[a]
        if not along > 0:
            continue
        lateral = abs(rx * uy[a] - ry * ux[a])
        R = radius[a] + radius[b] + margin
        if not lateral < 2 * R:
            continue
        gap = np.hypot(rx, ry) - R
        if not gap < reach:
            continue
        gx, gy = goal[a, 0] - pos[a, 0], goal[a, 1] - pos[a, 1]
        if along > gx * ux[a] + gy * uy[a] and np.hypot(pos[b, 0] - goal[a, 0], pos[b, 1] - goal[a, 1]) >= R:
            continue                      # beyond the goal (False for NaN: no goal)
        vx, vy = vel[b, 0], vel[b, 1]
        s_j = np.hypot(vx, vy)
        if not ((vx * ux[a] + vy * uy[a]) < cos_term * s_j or s_j <= moving):
            continue
        if not ((vx - vpref[a, 0]) * rx + (vy - vpref[a, 1]) * ry) < 0:
            continue
        strength = 1.0 - gap / reach
        strength = min(max(strength, 0.0), 1.0)
        value = strength * max_turn
        if value > angle[a]:
            angle[a] = value
    return angle


@njit(cache=True)
def held_by_peers(bodies: PairBodies, margin: float, moving: float) -> np.ndarray:
    """Robots with a body within a metre of free gap that is not a moving robot of higher
    priority: an active robot of equal or lower priority, an arrived robot, a still obstacle."""
    i, j, pos, vel, radius, priority, done = bodies
    nr = len(done)
    out = np.zeros(nr, np.bool_)
    for p in range(len(i)):
        a, b = i[p], j[p]
        if out[a]:
            continue
        if b < nr:
            if not (done[b] or priority[b] <= priority[a]):
                continue
        elif not np.hypot(vel[b, 0], vel[b, 1]) <= moving:
            continue
        gap = np.hypot(pos[b, 0] - pos[a, 0], pos[b, 1] - pos[a, 1]) - radius[a] - radius[b] - margin
        if gap < 1.0:
            out[a] = True
    return out
