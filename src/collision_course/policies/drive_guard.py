"""priority_orca's brake guard: a driven robot never relies on a lower one clearing its path
further than its own brakes reach.

With omni robots, a robot that takes none of a pair (it has the higher priority, or the other
is a parked robot that yields) can count on the other: should that one run out of room, it
stops, and the higher one, told so in the same solve, avoids it as a still body (case (b) of
priority_orca's "Safety"). A driven robot cannot stop at once. Measured in the walled rooms
(unicycle, 1 m/s^2): a robot at 1.2 m/s ignored a slow lower-priority one turning across its
path until that one ran out of room and stopped 0.7 m ahead, inside the higher robot's own
braking distance, and the pair touched; a parked robot that had to turn before it could move
aside did the same to a robot arriving at full speed.

So each driven robot i also keeps, against each robot j it takes none of, the ORCA half-plane
of the whole avoidance (alpha 1) against j's braking velocity (what j does if it stops now,
`ReachSet.halt`) within i's own stopping time plus a control step. While that half-plane holds,
j stopping now leaves i the time to brake before the two meet: the pair is kept out of i's
braking distance of where j would stop, and nothing more is asked of the higher robot while the
lower one is not in its way. The half-planes are rows of i's own program (as walls are), never
relaxed: a robot whose program then has no room brakes, which is what it must do.

The half-plane is orca_core.avoid_all (RVO2's geometry, the formulas of
tests/reference/orca.py:pair_halfplanes over arrays).
"""
from __future__ import annotations

import numpy as np

from .orca_core import avoid_all


def brake_guard(i: np.ndarray, j: np.ndarray, relies: np.ndarray, driven: np.ndarray,
                rel_pos: np.ndarray, R: np.ndarray, vel_i: np.ndarray, halt_j: np.ndarray,
                stop_time: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The guard's rows (owner, n, b): for each pair (i, j) where driven robot i relies on
    robot j (`relies`: i takes none of the pair), ORCA's half-plane against j braking
    (`halt_j`, per pair) within i's stopping time plus a step. Pairs farther apart than both
    can close in that time give no row (it could not bind)."""
    horizon = stop_time[i] + dt
    closing = (np.hypot(vel_i[:, 0], vel_i[:, 1]) + np.hypot(halt_j[:, 0], halt_j[:, 1])) * horizon
    gap = np.hypot(rel_pos[:, 0], rel_pos[:, 1]) - R
    k = np.flatnonzero(relies & driven[i] & (gap < closing))
    if not len(k):
        return np.empty(0, np.int64), np.empty((0, 2)), np.empty(0)
    n, b = avoid_all(rel_pos[k], vel_i[k] - halt_j[k], R[k], vel_i[k], horizon[k], dt)
    return i[k].astype(np.int64), n, b
