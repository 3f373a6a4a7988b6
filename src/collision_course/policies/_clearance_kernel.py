"""Compiled kernel of clearance.body_margin: one pass over (pair, candidate), min into rows.

Why: in dense traffic a turning robot checks ~20 candidate velocities against ~30 nearby
bodies; as numpy that is a dozen (pairs x candidates) temporaries and a sort to reduce them
by row (docs/performance.md has what that cost). Here each pair's candidates are evaluated in
registers and folded straight into the row's minimum; the exact distance (hypot) is taken
only where the squared one says the pair might lower that minimum. The arithmetic is the numpy version's,
operation for operation (no fastmath), and a minimum does not depend on order, so margins are
bit-identical (tests/test_clearance_kernel.py).

reference: tests/reference/clearance.py:body_margin (and clearance.closest_gap for pair_gap_kernel).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim._sort_kernel import sort_by_key
from ..sim.kernel_types import Bodies
from ..sim.liveness import MOVING_SPEED  # a global: numba freezes it into the kernel
from .tolerances import DIV_GUARD, ROUNDING  # globals too

# m a body must be beyond `out` (below) to be screened out: far above rounding, so a screened
# body's margin is positive for every candidate
SCREEN_SLACK = 1e-6


class Check(NamedTuple):
    """What a candidate velocity must keep: a gap of `clearance` (m) over `horizon` (s), over
    `static_horizon` against a body standing still (the same as `horizon`: no such rule), a
    body already nearer than clearance held at its gap now less `eps` (clearance.GAP_TOL)."""

    horizon: float
    static_horizon: float
    clearance: float
    eps: float


@njit(cache=True)
def body_margin_kernel(bodies: Bodies, me: np.ndarray, rows: np.ndarray, other: np.ndarray, V: np.ndarray,
                       check: Check, score: np.ndarray) -> np.ndarray:
    """score[rows[k], c] = min(score, margin of candidate c of robot me[rows[k]] against other[k])."""
    x, y, vx, vy, radius = bodies
    horizon, static_horizon, clearance, eps = check
    use_static = static_horizon != horizon   # else a still body's horizon is the same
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
            t = -(dpx * dvx + dpy * dvy) / max(vv, DIV_GUARD)
            t = min(max(t, 0.0), h)
            ex, ey = dpx + dvx * t, dpy + dvy * t
            # most pairs do not lower the minimum: tell that from the squared distance, with a
            # margin far above rounding, and pay for the exact hypot only where it might
            bound = score[row, c] + accept + R
            if bound > 0.0 and ex * ex + ey * ey > bound * bound * (1.0 + ROUNDING):
                continue
            value = (math.hypot(ex, ey) - R) - accept
            if value < score[row, c]:
                score[row, c] = value
    return score


@njit(cache=True)
def _closest(dpx: float, dpy: float, ovx: float, ovy: float, h: float, Vx: float, Vy: float) -> tuple[float, float]:
    """The offset at closest approach within h of a body at dp moving at ov, from a robot
    moving at V: body_margin_kernel's arithmetic, operation for operation."""
    dvx = ovx - Vx
    dvy = ovy - Vy
    vv = dvx * dvx + dvy * dvy
    t = -(dpx * dvx + dpy * dvy) / max(vv, DIV_GUARD)
    t = min(max(t, 0.0), h)
    ex, ey = dpx + dvx * t, dpy + dvy * t
    return ex, ey


@njit(cache=True)
def _fails(bpx: np.ndarray, bpy: np.ndarray, bvx: np.ndarray, bvy: np.ndarray, bR: np.ndarray, bacc: np.ndarray,
           bh: np.ndarray, k: int, Vx: float, Vy: float, below: float) -> float:
    """Margin of candidate (Vx, Vy) against body k if it is below `below`, else `below`:
    the squared-distance screen of body_margin_kernel, then its exact arithmetic. The near
    bodies' columns come flat, not as a tuple: this runs per (candidate, body), where
    unpacking a tuple of arrays costs reference counts (docs/performance.md)."""
    ex, ey = _closest(bpx[k], bpy[k], bvx[k], bvy[k], bh[k], Vx, Vy)
    bound = below + bacc[k] + bR[k]
    if bound > 0.0 and ex * ex + ey * ey > bound * bound * (1.0 + ROUNDING):
        return below
    value = (math.hypot(ex, ey) - bR[k]) - bacc[k]
    return value if value < below else below


@njit(cache=True)
def first_clear_kernel(bodies: Bodies, me: np.ndarray, adjacency: tuple[np.ndarray, np.ndarray], reach2: float,
                       V: np.ndarray, check: Check, wall: np.ndarray,
                       result: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per robot me[row]: the first candidate V[row, c] that keeps clear of every body within
    sqrt(reach2) (read from the CSR list adjacency = (start, nbr)) and of the walls (wall:
    (m, C) margins, +inf where none), else the one with the largest margin, written to
    result = (pick, blocked): blocked[row] when none clears.

    The same choice as first_clear(min(body_margin(...), wall)) over every body within
    reach, without computing every margin. Candidates are tried in order, and each fails at
    its first body with a negative margin (the body that failed the previous candidate is
    tried first: it usually fails the next too). Only for a
    robot none of whose candidates clears are margins needed, for the largest: a candidate
    is dropped as soon as its running minimum is no larger than the best so far (it cannot
    be the first of the largest), the others are computed exactly as body_margin_kernel
    does. A minimum does not depend on order, so the pick is the same.
    """
    x, y, vx, vy, radius = bodies
    start, nbr = adjacency
    horizon, static_horizon, clearance, eps = check
    pick, blocked = result
    m, C = V.shape[0], V.shape[1]
    deg = 0
    for row in range(m):
        deg = max(deg, start[me[row] + 1] - start[me[row]])
    speed = np.empty(len(x))                    # once per body, not once per pair
    for o in range(len(x)):
        speed[o] = math.hypot(vx[o], vy[o])
    bpx, bpy, bvx, bvy = np.empty(deg), np.empty(deg), np.empty(deg), np.empty(deg)
    bR, bacc, bh = np.empty(deg), np.empty(deg), np.empty(deg)
    failed_at = np.empty(C, np.int64)
    upper = np.empty(C)
    order = np.empty(C, np.int64)
    for row in range(m):
        r = me[row]
        xr, yr = x[r], y[r]
        fastest = 0.0
        for c in range(C):
            fastest = max(fastest, V[row, c, 0] * V[row, c, 0] + V[row, c, 1] * V[row, c, 1])
        fastest = math.sqrt(fastest)
        K = 0
        for q in range(start[r], start[r + 1]):    # listed without a branch: kept if K moves on
            o = nbr[q]
            dpx, dpy = x[o] - xr, y[o] - yr
            d2 = dpx * dpx + dpy * dpy
            R = radius[r] + radius[o]
            h = static_horizon if speed[o] < MOVING_SPEED else horizon
            # a body farther than `out` cannot come within clearance in h under any candidate
            # of this robot: its margin is positive for all of them (by a micrometre, far
            # beyond rounding), so it can neither fail one nor be the smallest of one that fails
            out = (fastest + speed[o]) * h + clearance + R + SCREEN_SLACK
            bpx[K], bpy[K], bvx[K], bvy[K], bR[K], bh[K] = dpx, dpy, vx[o], vy[o], R, h
            K += (d2 <= reach2) & (d2 <= out * out)
        for k in range(K):
            # accept = min(clearance, gap now - eps): plainly clearance for a body well
            # beyond it (the squared screen's margin is far above rounding), so the exact
            # distance is taken only for the near ones
            far = bR[k] + clearance + eps
            if bpx[k] * bpx[k] + bpy[k] * bpy[k] > far * far * (1.0 + ROUNDING):
                bacc[k] = clearance
            else:
                bacc[k] = min(clearance, (math.hypot(bpx[k], bpy[k]) - bR[k]) - eps)
        witness = -1
        found = -1
        for c in range(C):
            failed_at[c] = -1
            upper[c] = wall[row, c]                 # an upper bound of the margin, once it fails
            if not wall[row, c] >= 0.0:
                continue
            Vx, Vy = V[row, c, 0], V[row, c, 1]
            if witness >= 0:
                value = _fails(bpx, bpy, bvx, bvy, bR, bacc, bh, witness, Vx, Vy, 0.0)
                if value < 0.0:
                    failed_at[c], upper[c] = witness, value
                    continue
            for k in range(K):
                if k != witness:
                    value = _fails(bpx, bpy, bvx, bvy, bR, bacc, bh, k, Vx, Vy, 0.0)
                    if value < 0.0:
                        failed_at[c] = witness = k
                        upper[c] = value
                        break
            if failed_at[c] < 0:
                found = c
                break
        if found >= 0:
            pick[row] = found
            blocked[row] = False
            continue
        # none clears: the first of the largest margins. Candidates are computed the least
        # bad first (by the bound their first failure gave), so that a large best is known
        # early; one is dropped as soon as its running minimum shows it cannot beat the best
        # (smaller, or equal and later: ties go to the first, as argmax's)
        for c in range(C):
            order[c] = c
        sort_by_key(order, C, upper, True)          # upper descending, stable
        best, top = -1, -np.inf
        for a in range(C):
            c = order[a]
            if best >= 0 and (upper[c] < top or (upper[c] == top and c > best)):
                continue
            Vx, Vy = V[row, c, 0], V[row, c, 1]
            score = wall[row, c]
            first = failed_at[c]
            if first >= 0:
                score = _fails(bpx, bpy, bvx, bvy, bR, bacc, bh, first, Vx, Vy, score)
            dropped = best >= 0 and (score < top or (score == top and c > best))
            if not dropped:
                for k in range(K):
                    if k != first:
                        score = _fails(bpx, bpy, bvx, bvy, bR, bacc, bh, k, Vx, Vy, score)
                        if best >= 0 and (score < top or (score == top and c > best)):
                            dropped = True
                            break
            if not dropped:
                best, top = c, score
        pick[row] = best
        blocked[row] = True
    return pick, blocked


@njit(cache=True)
def pair_gap_kernel(x: np.ndarray, y: np.ndarray, pairs: tuple[np.ndarray, np.ndarray],
                    dv: tuple[np.ndarray, np.ndarray], R: np.ndarray, horizon: float, out: np.ndarray) -> np.ndarray:
    """out[k] = clearance.closest_gap of pair (a[k], b[k]) = pairs at relative velocity
    (dvx[k], dvy[k]) = dv, with the positions (x, y) gathered inside: the numpy version's
    operations, in its order, per pair."""
    a, b = pairs
    dvx, dvy = dv
    for k in range(len(a)):
        dpx, dpy = x[b[k]] - x[a[k]], y[b[k]] - y[a[k]]
        ux, uy = dvx[k], dvy[k]
        vv = ux * ux + uy * uy
        t = -(dpx * ux + dpy * uy) / max(vv, DIV_GUARD)
        t = min(max(t, 0.0), horizon)
        out[k] = math.hypot(dpx + ux * t, dpy + uy * t) - R[k]
    return out
