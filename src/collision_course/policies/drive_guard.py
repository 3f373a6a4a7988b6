"""priority_orca's brake guards: a driven robot never relies on a lower one clearing its path
further than its own brakes reach, nor brakes where a cart would run into it.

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

`cart_guard` is the same idea against the bodies that never yield (carts): they do not stop
for a driven robot that brakes in their street, so each driven robot keeps its own braking
path clear of them over its stopping time.
"""
from __future__ import annotations

import numpy as np

from .orca_core import avoid_all
from .tolerances import DIV_GUARD

# m: how far inside its present distance a pair (a robot and a body or a wall) may be held, in
# priority_orca and here: the rounding of that distance must not make its program infeasible
HOLD_SLACK = 1e-6
# the least share of its speed that the braking chord is taken at (cart_guard divides by it)
LEAST_CHORD = 1e-3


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


def cart_guard(i: np.ndarray, j: np.ndarray, moving_obstacle: np.ndarray, driven: np.ndarray,
               rel_pos: np.ndarray, R: np.ndarray, vel_i: np.ndarray, vel_j: np.ndarray,
               speed: np.ndarray, brake: np.ndarray, stop_time: np.ndarray,
               dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows (owner, n, b) that keep each driven robot's braking path clear of the moving bodies
    that never yield (carts), over its stopping time plus a step.

    A driven robot whose program runs out of room brakes, and a cart does not stop for it: a
    robot crossing a cart's street that brakes there is hit (diff drive, intersection dev seed 0
    and 1). Braking from velocity v at a, the robot comes x(t) = |v| t - a t^2 / 2 along v; over
    the horizon T that is within (s - m)^2 / (2 a) of the chord at velocity m v / s
    (m its mean speed over T, s = |v|; x is concave, so it runs ahead of the chord by at most
    that, where its speed has come down to m). So ORCA's half-plane of the whole
    avoidance against the cart, for the chord velocity f v (f = m / s at the robot's speed now)
    and the radius grown by that stray, is n . (f v) >= b: a half-plane in v. While it holds,
    the robot may brake at any step and not meet the cart while it brakes. Where it then
    stands is not checked: over the whole horizon (3 s) the rows left the robots no room
    among each other, and they braked into each other (robot-robot contacts in all five dev
    runs of the diff drive's intersection). A pair already nearer than the grown
    radius is held at the gap it has. Pairs farther apart than both can close in that time give
    no row."""
    horizon = stop_time[i] + dt
    s = speed[i]
    a = brake[i]
    stands = s <= a * horizon
    dist_brake = np.where(stands, s * s / (2.0 * a), s * horizon - a * horizon ** 2 / 2.0)
    m = np.clip(dist_brake / horizon, 0.0, s)
    stray = (s - m) ** 2 / (2.0 * a)
    f = np.where(s > 0, m / np.maximum(s, DIV_GUARD), 1.0)
    f = np.maximum(f, LEAST_CHORD)
    dist = np.hypot(rel_pos[:, 0], rel_pos[:, 1])
    closing = (np.hypot(vel_i[:, 0], vel_i[:, 1]) + np.hypot(vel_j[:, 0], vel_j[:, 1])) * horizon + stray
    k = np.flatnonzero(moving_obstacle & driven[i] & np.isfinite(a) & (dist - R < closing))
    if not len(k):
        return np.empty(0, np.int64), np.empty((0, 2)), np.empty(0)
    Rk = np.minimum(R[k] + stray[k], np.maximum(R[k], dist[k] - HOLD_SLACK))
    chord = vel_i[k] * f[k, None]
    n, b = avoid_all(rel_pos[k], chord - vel_j[k], Rk, chord, horizon[k], dt)
    return i[k].astype(np.int64), n, b / f[k]
