"""Compiled Walls.nearest for worlds with few wall segments (sim/walls.py says when).

With a handful of segments (a room's four sides, a few obstacles) the broad phase of
Walls.nearest (two KD-trees and a sparse distance matrix per call) costs more than looking at
every (body, segment) pair, and priority_orca asks it twice a step.
This kernel walks the pairs body by body, wall by wall, segment by segment, with Walls.closest's
operations in its order, keeps per (body, wall) the first segment of least gap (as the stable
sort does) and drops answers beyond `reach`, so it returns the same rows bit for bit
(tests/test_walls_kernel.py). The broad phase only ever skips pairs whose gap exceeds reach.

reference: Walls.nearest's broad-phase path with Walls.closest (sim/walls.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .kernel_types import Capsules
from .tolerances import DIV_GUARD, NO_DIRECTION  # globals: numba freezes them into the kernel


@njit(cache=True)
def nearest_all(pos: np.ndarray, radius: np.ndarray, n: int, segments: Capsules, seg_wall: np.ndarray,
                n_walls: int, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(body, wall, gap, normal, closest point) per (body, wall) within reach, by body then wall,
    for the first n bodies against the segments, segment s belonging to wall seg_wall[s]."""
    a, b, seg_radius = segments
    S = len(a)
    out_b = np.empty(n * n_walls, np.int64)
    out_w = np.empty(n * n_walls, np.int64)
    out_g = np.empty(n * n_walls)
    out_n = np.empty((n * n_walls, 2))
    out_c = np.empty((n * n_walls, 2))
    # per segment: ab, L2 = max(|ab|^2, DIV_GUARD), its left normal
    abx = np.empty(S)
    aby = np.empty(S)
    L2 = np.empty(S)
    lx = np.empty(S)
    ly = np.empty(S)
    for s in range(S):
        abx[s] = b[s, 0] - a[s, 0]
        aby[s] = b[s, 1] - a[s, 1]
        L2[s] = max(abx[s] * abx[s] + aby[s] * aby[s], DIV_GUARD)
        q = np.sqrt(L2[s])
        lx[s] = -aby[s] / q
        ly[s] = abx[s] / q
    m = 0
    best_g = np.empty(n_walls)
    best_s = np.empty(n_walls, np.int64)
    best_n = np.empty((n_walls, 2))
    best_c = np.empty((n_walls, 2))
    for k in range(n):
        px, py = pos[k, 0], pos[k, 1]
        for w in range(n_walls):
            best_s[w] = -1
        for s in range(S):
            t = ((px - a[s, 0]) * abx[s] + (py - a[s, 1]) * aby[s]) / L2[s]
            t = min(max(t, 0.0), 1.0)
            cx = a[s, 0] + t * abx[s]
            cy = a[s, 1] + t * aby[s]
            dx = px - cx
            dy = py - cy
            dist = np.hypot(dx, dy)
            g = (dist - seg_radius[s]) - radius[k]
            w = seg_wall[s]
            if best_s[w] < 0 or g < best_g[w]:
                best_s[w] = s
                best_g[w] = g
                if dist > NO_DIRECTION:
                    dd = max(dist, DIV_GUARD)
                    best_n[w, 0] = dx / dd
                    best_n[w, 1] = dy / dd
                else:
                    best_n[w, 0] = lx[s]
                    best_n[w, 1] = ly[s]
                best_c[w, 0] = cx
                best_c[w, 1] = cy
        for w in range(n_walls):
            if best_s[w] >= 0 and best_g[w] <= reach:
                out_b[m] = k
                out_w[m] = w
                out_g[m] = best_g[w]
                out_n[m, 0] = best_n[w, 0]
                out_n[m, 1] = best_n[w, 1]
                out_c[m, 0] = best_c[w, 0]
                out_c[m, 1] = best_c[w, 1]
                m += 1
    return out_b[:m].copy(), out_w[:m].copy(), out_g[:m].copy(), out_n[:m].copy(), out_c[:m].copy()
