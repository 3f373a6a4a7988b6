"""Compiled kernel of clearance.body_margin: one pass over (pair, candidate), min into rows.

Why: in dense traffic a turning robot checks ~20 candidate velocities against ~30 nearby
bodies; as numpy that is a dozen (pairs x candidates) temporaries and a sort to reduce them
by row, 80% of the priority policy's step. Here each pair's candidates are evaluated in
registers and folded straight into the row's minimum; the exact distance (hypot) is taken
only where the squared one says the pair might lower that minimum. The arithmetic is the numpy version's,
operation for operation (no fastmath), and a minimum does not depend on order, so margins are
bit-identical (tests/test_clearance_kernel.py).
"""
from __future__ import annotations

import math

from numba import njit

from ..sim.liveness import MOVING_SPEED  # a global: numba freezes it into the kernel


@njit(cache=True)
def body_margin_kernel(x, y, vx, vy, radius, me, rows, other, V, horizon, static_horizon,
                       use_static, clearance, eps, score):
    """score[rows[k], c] = min(score, margin of candidate c of robot me[rows[k]] against other[k])."""
    C = V.shape[1]
    for k in range(len(rows)):
        row = rows[k]
        r, o = me[row], other[k]
        dpx, dpy = x[o] - x[r], y[o] - y[r]
        R = radius[r] + radius[o]
        now = math.hypot(dpx, dpy) - R
        accept = min(clearance, now - eps)
        h = horizon
        if use_static and math.hypot(vx[o], vy[o]) < MOVING_SPEED:
            h = static_horizon
        for c in range(C):
            dvx = vx[o] - V[row, c, 0]
            dvy = vy[o] - V[row, c, 1]
            vv = dvx * dvx + dvy * dvy
            t = -(dpx * dvx + dpy * dvy) / max(vv, 1e-300)
            t = min(max(t, 0.0), h)
            ex, ey = dpx + dvx * t, dpy + dvy * t
            # most pairs do not lower the minimum: tell that from the squared distance, with a
            # margin far above rounding, and pay for the exact hypot only where it might
            bound = score[row, c] + accept + R
            if bound > 0.0 and ex * ex + ey * ey > bound * bound * (1.0 + 1e-9):
                continue
            value = (math.hypot(ex, ey) - R) - accept
            if value < score[row, c]:
                score[row, c] = value
    return score
