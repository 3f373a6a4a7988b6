"""Compiled kernel of priority_orca's neighbour search: the k nearest bodies of every robot
within a reach, without a KD-tree (one pass over all robots, O(k) scratch a robot).

reference: scipy.spatial.cKDTree.query (tests/test_orca_waves.py compares the sets).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..sim._sort_kernel import group, insert_sorted
from .tolerances import ROUNDING

# m: the smallest cell of the search grid (bodies all in one place)
LEAST_CELL = 1e-6


@njit(cache=True)
def nearest_within(pos: np.ndarray, nr: int, k: int, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """What cKDTree(pos).query(pos[:nr], k, distance_upper_bound=reach) answers, as a set per
    row: the k nearest bodies (the robot itself among them) with squared distance below
    reach^2, the index len(pos) filling the rest. The tree breaks a tie at the k-th distance
    by the order it happens to visit the points, so rows with such a tie are flagged for the
    caller to ask the tree itself; every other row's set is fixed by the distances alone.

    A uniform grid of about one body a cell, searched ring by ring until the ring is
    farther than the (k+1)-th nearest found (or than reach): O(k) work a robot, no tree."""
    n = len(pos)
    idx = np.full((nr, k), n, np.int64)
    tie = np.zeros(nr, np.bool_)
    if nr == 0 or n == 0:
        return idx, tie
    xmin, ymin, xmax, ymax = pos[0, 0], pos[0, 1], pos[0, 0], pos[0, 1]
    for b in range(n):
        xmin, xmax = min(xmin, pos[b, 0]), max(xmax, pos[b, 0])
        ymin, ymax = min(ymin, pos[b, 1]), max(ymax, pos[b, 1])
    w, hgt = xmax - xmin, ymax - ymin
    h = max(math.sqrt(w * hgt / n), max(w, hgt) / n, LEAST_CELL)
    gx, gy = int(w / h) + 1, int(hgt / h) + 1
    while gx * gy > 4 * n + 16:
        h *= 2.0
        gx, gy = int(w / h) + 1, int(hgt / h) + 1
    cell = np.empty(n, np.int64)
    for b in range(n):
        cx = min(int((pos[b, 0] - xmin) / h), gx - 1)
        cy = min(int((pos[b, 1] - ymin) / h), gy - 1)
        cell[b] = cy * gx + cx
    start, items = group(cell, gx * gy)
    r2 = reach * reach
    bd = np.empty(k + 1)
    bi = np.empty(k + 1, np.int64)
    for a in range(nr):
        ax, ay = pos[a, 0], pos[a, 1]
        cx, cy = cell[a] % gx, cell[a] // gx
        fx, fy = ax - xmin - cx * h, ay - ymin - cy * h      # where in its cell (~0..h)
        m = 0
        rho = 0
        while True:
            for yy in range(cy - rho, cy + rho + 1):
                if yy < 0 or yy >= gy:
                    continue
                edge_row = yy == cy - rho or yy == cy + rho
                step = 1 if edge_row else 2 * rho
                xx = cx - rho
                while xx <= cx + rho:
                    if 0 <= xx < gx:
                        c = yy * gx + xx
                        for t in range(start[c], start[c + 1]):
                            b = items[t]
                            dx = ax - pos[b, 0]
                            dy = ay - pos[b, 1]
                            d2 = dx * dx + dy * dy
                            if not d2 < r2:
                                continue
                            if m == k + 1 and not d2 < bd[k]:
                                continue
                            m = insert_sorted(bd, bi, m, d2, b)   # into the k+1 nearest
                    xx += step
            # nothing unvisited is nearer than the edge of the (2 rho + 1)^2 block of cells
            reach_out = rho * h + min(fx, h - fx, fy, h - fy)
            if m == k + 1 and reach_out > math.sqrt(bd[k]) * (1 + ROUNDING) + ROUNDING:
                break
            if reach_out > reach * (1 + ROUNDING) + ROUNDING:
                break
            if cx - rho <= 0 and cy - rho <= 0 and cx + rho >= gx - 1 and cy + rho >= gy - 1:
                break
            rho += 1
        for u in range(min(m, k)):
            idx[a, u] = bi[u]
        tie[a] = m == k + 1 and bd[k - 1] == bd[k]
    return idx, tie
