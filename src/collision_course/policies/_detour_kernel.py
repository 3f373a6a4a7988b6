"""Compiled parts of the detour planner (detour.py): the occupancy grid and its shortest paths.

Planning with scipy means a KD-tree query per still body, an edge list of the whole
8-connected grid, a sparse matrix and its transpose, and Dijkstra over every cell, per robot
whose deadlock starts (docs/performance.md has what that cost). Here the grid is
implicit (a cell's neighbours are computed, not stored), and the search stops as soon as
every cell the robot may start from is settled.

The answers are scipy's, bit for bit, because the search is the same algorithm step by step.
scipy (1.15 on) keeps a queue of (-distance, cell) pairs, pushes a cell again whenever its
distance strictly drops (the predecessor is the cell that made it drop) and skips stale
entries. The pairs are distinct, so the order in which cells are settled is a total order,
(distance ascending, then cell index descending), whatever the heap's inner layout; this
kernel settles them in that order with its own binary heap. Edges join two free cells only,
with the same weights (cell, and hypot(1, 1) * cell) and the same `dist + w` sums. A settled
cell's distance and predecessor never change afterwards (weights are positive), so stopping
early leaves those of the settled cells as the full search has them.
tests/test_detour_kernel.py checks distances and predecessors against scipy on random grids.

reference: tests/reference/detour.py:scipy_search (grid_dijkstra), :FormerPlanner (the planner
as it was: KD-tree ball queries for block_discs).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim.kernel_types import Circles


class Grid(NamedTuple):
    """The planner's nx x ny grid of square cells (m), cell (ix, iy) = index iy * nx + ix:
    its lower-left corner (x0, y0) and its cell centres' coordinates cx (nx,), cy (ny,)."""

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    cx: np.ndarray
    cy: np.ndarray


@njit(cache=True)
def block_discs(blocked: np.ndarray, grid: Grid, discs: Circles) -> None:
    """Mark every cell whose centre (cx[ix], cy[iy]) lies within discs.r[b] of disc b's centre:
    squared distance <= its radius squared, as the KD-tree's ball query compares it."""
    x0, y0, cell, nx, ny, cx, cy = grid
    px, py, reach = discs
    for b in range(len(px)):
        r = reach[b]
        rr = r * r
        lo_x = max(0, int(np.floor((px[b] - r - x0) / cell)) - 1)
        hi_x = min(nx - 1, int(np.floor((px[b] + r - x0) / cell)) + 1)
        lo_y = max(0, int(np.floor((py[b] - r - y0) / cell)) - 1)
        hi_y = min(ny - 1, int(np.floor((py[b] + r - y0) / cell)) + 1)
        for iy in range(lo_y, hi_y + 1):
            dy = cy[iy] - py[b]
            for ix in range(lo_x, hi_x + 1):
                dx = cx[ix] - px[b]
                if dx * dx + dy * dy <= rr:
                    blocked[iy * nx + ix] = True


@njit(cache=True)
def grid_dijkstra(free: np.ndarray, nx: int, ny: int, cell: float, source: int,
                  targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances to `source` over the free cells of an nx x ny 8-connected grid, and each
    cell's predecessor on its shortest path (-9999 where none), as scipy's dijkstra(directed=
    False) returns them for the grid's edge list; the search stops once every cell of
    `targets` is settled (the others keep what they have by then).

    The queue is a binary heap of (distance, cell) entries ordered nearer first, then higher
    cell index (scipy's order); entries move into the hole rather than being swapped."""
    n = nx * ny
    dist = np.full(n, np.inf)
    pred = np.full(n, -9999, np.int32)
    done = np.zeros(n, np.bool_)
    is_target = np.zeros(n, np.bool_)
    waiting = 0
    for t in targets:
        if not is_target[t]:
            is_target[t] = True
            waiting += 1
    diag = np.hypot(1.0, 1.0) * cell
    straight = 1.0 * cell
    cap = 8 * n + 1                       # a cell is pushed at most once per neighbour, plus the source
    hd = np.empty(cap)
    hc = np.empty(cap, np.int64)
    size = 1
    hd[0], hc[0] = 0.0, source
    dist[source] = 0.0
    while size > 0:
        dv, v = hd[0], hc[0]
        size -= 1
        if size > 0:                      # the last entry sinks from the root
            ld, lc = hd[size], hc[size]
            k = 0
            while True:
                a = 2 * k + 1
                if a >= size:
                    break
                b = a + 1
                if b < size and (hd[b] < hd[a] or (hd[b] == hd[a] and hc[b] > hc[a])):
                    a = b
                if hd[a] < ld or (hd[a] == ld and hc[a] > lc):
                    hd[k], hc[k] = hd[a], hc[a]
                    k = a
                else:
                    break
            hd[k], hc[k] = ld, lc
        if dist[v] < dv:                  # stale: v was settled at a shorter distance
            continue
        done[v] = True
        if is_target[v]:
            waiting -= 1
            if waiting == 0:
                break
        x = v % nx
        y = v // nx
        for e in range(8):                # neighbours; the order does not change the answer
            if e == 0:
                if x + 1 >= nx:
                    continue
                u, w = v + 1, straight
            elif e == 1:
                if y + 1 >= ny or x < 1:
                    continue
                u, w = v + nx - 1, diag
            elif e == 2:
                if y + 1 >= ny:
                    continue
                u, w = v + nx, straight
            elif e == 3:
                if y + 1 >= ny or x + 1 >= nx:
                    continue
                u, w = v + nx + 1, diag
            elif e == 4:
                if y < 1 or x < 1:
                    continue
                u, w = v - nx - 1, diag
            elif e == 5:
                if y < 1:
                    continue
                u, w = v - nx, straight
            elif e == 6:
                if y < 1 or x + 1 >= nx:
                    continue
                u, w = v - nx + 1, diag
            else:
                if x < 1:
                    continue
                u, w = v - 1, straight
            if not free[u]:
                continue
            nxt = dv + w
            if dist[u] > nxt:
                dist[u] = nxt
                pred[u] = v
                k = size                  # push: the new entry rises from the end
                size += 1
                while k > 0:
                    p = (k - 1) // 2
                    if nxt < hd[p] or (nxt == hd[p] and u > hc[p]):
                        hd[k], hc[k] = hd[p], hc[p]
                        k = p
                    else:
                        break
                hd[k], hc[k] = nxt, u
    dist[~done] = np.inf
    return dist, pred
