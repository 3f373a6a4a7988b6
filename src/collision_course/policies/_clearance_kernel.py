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

import numpy as np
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


@njit(cache=True)
def _closest(dpx, dpy, ovx, ovy, h, Vx, Vy):
    """The offset at closest approach within h of a body at dp moving at ov, from a robot
    moving at V: body_margin_kernel's arithmetic, operation for operation."""
    dvx = ovx - Vx
    dvy = ovy - Vy
    vv = dvx * dvx + dvy * dvy
    t = -(dpx * dvx + dpy * dvy) / max(vv, 1e-300)
    t = min(max(t, 0.0), h)
    ex, ey = dpx + dvx * t, dpy + dvy * t
    return ex, ey


@njit(cache=True)
def first_clear_kernel(x, y, vx, vy, radius, me, start, nbr, reach2, V, horizon, static_horizon,
                       clearance, eps, wall, pick, blocked):
    """Per robot me[row]: the first candidate V[row, c] that keeps clear of every body within
    sqrt(reach2) (read from the CSR list start/nbr) and of the walls (wall: (m, C) margins,
    +inf where none), else the one with the largest margin; blocked[row] when none clears.

    The same choice as first_clear(min(body_margin(...), wall)) over the bodies `around`
    returned, without computing every margin: candidates are tried in order and a candidate
    fails at its first body with a negative margin (the body that failed the previous
    candidate is tried first: it usually fails the next as well). Only a robot none of whose
    candidates clears needs its exact margins, for the largest; those are computed as
    body_margin_kernel does, and a minimum does not depend on order, so the pick is the same.
    """
    m, C = V.shape[0], V.shape[1]
    deg = 0
    for row in range(m):
        deg = max(deg, start[me[row] + 1] - start[me[row]])
    bpx = np.empty(deg)
    bpy = np.empty(deg)
    bvx = np.empty(deg)
    bvy = np.empty(deg)
    bR = np.empty(deg)
    bacc = np.empty(deg)
    bh = np.empty(deg)
    score = np.empty(C)
    for row in range(m):
        r = me[row]
        xr, yr = x[r], y[r]
        K = 0
        for q in range(start[r], start[r + 1]):
            o = nbr[q]
            dpx, dpy = x[o] - xr, y[o] - yr
            if dpx * dpx + dpy * dpy > reach2:
                continue
            R = radius[r] + radius[o]
            now = math.hypot(dpx, dpy) - R
            bpx[K], bpy[K], bvx[K], bvy[K], bR[K] = dpx, dpy, vx[o], vy[o], R
            bacc[K] = min(clearance, now - eps)
            bh[K] = static_horizon if math.hypot(vx[o], vy[o]) < MOVING_SPEED else horizon
            K += 1
        witness = -1
        found = -1
        for c in range(C):
            if not wall[row, c] >= 0.0:
                continue
            Vx, Vy = V[row, c, 0], V[row, c, 1]
            ok = True
            if witness >= 0:
                k = witness
                ex, ey = _closest(bpx[k], bpy[k], bvx[k], bvy[k], bh[k], Vx, Vy)
                if (math.hypot(ex, ey) - bR[k]) - bacc[k] < 0.0:
                    ok = False
            if ok:
                for k in range(K):
                    if k == witness:
                        continue
                    ex, ey = _closest(bpx[k], bpy[k], bvx[k], bvy[k], bh[k], Vx, Vy)
                    bound = bacc[k] + bR[k]
                    if bound > 0.0 and ex * ex + ey * ey > bound * bound * (1.0 + 1e-9):
                        continue
                    if (math.hypot(ex, ey) - bR[k]) - bacc[k] < 0.0:
                        ok = False
                        witness = k
                        break
            if ok:
                found = c
                break
        if found >= 0:
            pick[row] = found
            blocked[row] = False
            continue
        # none clears: exact margins (body_margin_kernel's fold), then the largest, first of ties
        for c in range(C):
            score[c] = wall[row, c]
        for k in range(K):
            for c in range(C):
                ex, ey = _closest(bpx[k], bpy[k], bvx[k], bvy[k], bh[k], V[row, c, 0], V[row, c, 1])
                bound = score[c] + bacc[k] + bR[k]
                if bound > 0.0 and ex * ex + ey * ey > bound * bound * (1.0 + 1e-9):
                    continue
                value = (math.hypot(ex, ey) - bR[k]) - bacc[k]
                if value < score[c]:
                    score[c] = value
        best = 0
        for c in range(1, C):
            if score[c] > score[best]:
                best = c
        pick[row] = best
        blocked[row] = True
    return pick, blocked
