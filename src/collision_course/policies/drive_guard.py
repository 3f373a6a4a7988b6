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

reference: the half-plane is tests/reference/orca.py:pair_halfplanes (RVO2's geometry),
the same formulas over arrays.
"""
from __future__ import annotations

import numpy as np

from .tolerances import DIV_GUARD


def halfplanes(rel_pos: np.ndarray, rel_vel: np.ndarray, R: np.ndarray, v_self: np.ndarray,
               tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ORCA half-planes n . v >= b of robots at v_self taking all of each pair (alpha 1),
    horizon `tau` per pair; rel_pos = p_other - p_self, rel_vel = v_self - v_other. Overlapping
    pairs use the control step, to separate now (as the solver's own pairs do)."""
    dist_sq = (rel_pos * rel_pos).sum(-1)
    R_sq = R * R
    apart = dist_sq > R_sq
    inv = np.where(apart, 1.0 / tau, 1.0 / dt)[:, None]
    w = rel_vel - inv * rel_pos
    w_len_sq = (w * w).sum(-1)
    dot1 = (w * rel_pos).sum(-1)
    on_circle = ~apart | ((dot1 < 0) & (dot1 * dot1 > R_sq * w_len_sq))
    w_len = np.sqrt(np.maximum(w_len_sq, DIV_GUARD))
    unit_w = w / w_len[:, None]
    u_circle = ((R * inv[:, 0] - w_len)[:, None]) * unit_w
    leg = np.sqrt(np.maximum(dist_sq - R_sq, 0.0))
    px, py = rel_pos[:, 0], rel_pos[:, 1]
    left = px * w[:, 1] - py * w[:, 0] > 0
    d_left = np.column_stack((px * leg - py * R, px * R + py * leg))
    d_right = -np.column_stack((px * leg + py * R, -px * R + py * leg))
    direction = np.where(left[:, None], d_left, d_right) / np.maximum(dist_sq, DIV_GUARD)[:, None]
    u_leg = (rel_vel * direction).sum(-1)[:, None] * direction - rel_vel
    n_leg = np.column_stack((-direction[:, 1], direction[:, 0]))
    u = np.where(on_circle[:, None], u_circle, u_leg)
    n = np.where(on_circle[:, None], unit_w, n_leg)
    point = v_self + u
    return n, (n * point).sum(-1)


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
    n, b = halfplanes(rel_pos[k], vel_i[k] - halt_j[k], R[k], vel_i[k], horizon[k], dt)
    return i[k].astype(np.int64), n, b
