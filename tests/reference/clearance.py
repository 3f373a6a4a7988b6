"""numpy reference of policies/_clearance_kernel.py's body margins (tests/test_clearance_kernel.py)."""
from __future__ import annotations

import numpy as np

from collision_course.policies import clearance as cl
from collision_course.sim.liveness import MOVING_SPEED


def body_margin(pos, vel, radius, me, rows, other, V, horizon: float, clearance: float,
                      m: int, static_horizon: float | None = None) -> np.ndarray:
    """The former numpy body_margin: per (robot row, candidate) the smallest predicted margin."""
    score = np.full((m, V.shape[1]), np.inf)
    if len(rows) == 0:
        return score
    r = me[rows]
    # column by column, (M, 1) against (M, C): strided (M, C, 2) views cost four times as much
    x, y, vx, vy = pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1]
    dpx, dpy = (x[other] - x[r])[:, None], (y[other] - y[r])[:, None]
    R = radius[r] + radius[other]
    now = np.hypot(dpx[:, 0], dpy[:, 0]) - R
    dvx = vx[other][:, None] - V[..., 0][rows]
    dvy = vy[other][:, None] - V[..., 1][rows]
    h = horizon
    if static_horizon is not None:
        still = np.hypot(vx[other], vy[other]) < MOVING_SPEED
        h = np.where(still, static_horizon, horizon)[:, None]
    vv = dvx * dvx + dvy * dvy
    t = np.clip(-(dpx * dvx + dpy * dvy) / np.maximum(vv, 1e-300), 0.0, h)
    gap = np.hypot(dpx + dvx * t, dpy + dvy * t) - R[:, None]
    cl._reduce_rows(score, rows, gap - np.minimum(clearance, now - cl.GAP_TOL)[:, None])
    return score
