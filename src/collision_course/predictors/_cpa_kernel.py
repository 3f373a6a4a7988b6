"""Compiled kernel of `cpa`: gather, screen and time every candidate pair in one pass.

Why: in dense traffic a robot has dozens of candidate pairs and many warn; as numpy the
predictor gathers pair differences into (M, 2) arrays, masks the pairs moving apart, then
evaluates the closed form on the rest, a dozen temporaries of M each. Here each pair is read
from the position and velocity columns and judged in registers. The arithmetic is that of
CPAPredictor.judge and geometry.contact_time, operation for operation (no fastmath), so the
times are bit-identical (tests/test_cpa_kernel.py).

reference: CPAPredictor.judge (predictors/cpa.py) with geometry.contact_time.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..sim.kernel_types import Bodies


@njit(cache=True)
def _judge(dpx: float, dpy: float, dvx: float, dvy: float, R: float) -> tuple[bool, float]:
    """(may touch, contact time) of one pair: CPAPredictor.judge and geometry.contact_time."""
    closing = dpx * dvx + dpy * dvy <= 1e-9
    near = dpx * dpx + dpy * dpy <= R * R + 1e-9
    keep = closing or near
    t = np.inf
    if keep:
        qa = dvx * dvx + dvy * dvy
        qb = 2.0 * (dpx * dvx + dpy * dvy)
        qc = dpx * dpx + dpy * dpy - R * R
        if qc <= 0:
            t = 0.0
        else:
            disc = qb * qb - 4.0 * qa * qc
            if qb < 0 and disc >= 0 and qa > 0:
                t = max((-qb - math.sqrt(disc)) / (2.0 * qa), 0.0)
    return keep, t


@njit(cache=True)
def cpa_within(bodies: Bodies, pairs: np.ndarray, n_robots: int, r2: float,
               horizon: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, ttc) of the pairs (i < j, i a robot) among the rows `pairs` (either way round,
    any order) within sqrt(r2) (the broad phase's exact filter, NeighbourCache.pairs_within's
    arithmetic) that may touch within `horizon`, sorted by (i, j): what filtering the sorted
    list and judging it gives, with no sorted list of every candidate and no array of them.

    Two passes: a screen without branches (a robot's pair, within reach, closing or touching:
    the pairs `_judge` keeps) lists the survivors, then their contact times; the few hits are
    sorted at the end. Most pairs fail the screen one way or another, unpredictably, which a
    branch per pair paid for. A pair's differences only change sign with its orientation, so
    every product, and so every result, is the same either way round.
    """
    x, y, vx, vy, radius = bodies
    n = len(pairs)
    survivors = np.empty(n, np.int64)
    m = 0
    for k in range(n):
        a, b = pairs[k, 0], pairs[k, 1]
        dpx, dpy = x[b] - x[a], y[b] - y[a]
        dvx, dvy = vx[b] - vx[a], vy[b] - vy[a]
        R = radius[a] + radius[b]
        d2 = dpx * dpx + dpy * dpy
        survivors[m] = k
        m += (min(a, b) < n_robots) & (d2 <= r2) & ((dpx * dvx + dpy * dvy <= 1e-9) | (d2 <= R * R + 1e-9))
    oi = np.empty(m, np.int64)
    oj = np.empty(m, np.int64)
    ot = np.empty(m)
    hits = 0
    for q in range(m):
        k = survivors[q]
        a, b = min(pairs[k, 0], pairs[k, 1]), max(pairs[k, 0], pairs[k, 1])
        keep, t = _judge(x[b] - x[a], y[b] - y[a], vx[b] - vx[a], vy[b] - vy[a], radius[a] + radius[b])
        if keep and t <= horizon:
            oi[hits], oj[hits], ot[hits] = a, b, t
            hits += 1
    order = np.argsort(oi[:hits] * len(x) + oj[:hits])
    return oi[order], oj[order], ot[order]
