"""Compiled parts of the detour planner (detour.py): the occupancy grid and its shortest paths.

detour.plan used to build a KD-tree query per still body, an edge list of the whole 8-connected
grid, a sparse matrix and its transpose, and run scipy's Dijkstra over every cell, per robot
whose deadlock starts: about 30 ms a plan on a 57,600-cell grid, 71% of a swap100_mixed run.
Here the grid is implicit (a cell's neighbours are computed, not stored), and the search
stops as soon as every cell the robot may start from is settled.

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
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def block_discs(blocked, x0, y0, cell, nx, ny, cx, cy, px, py, reach):
    """Mark every cell whose centre (cx[ix], cy[iy]) lies within reach[b] of (px[b], py[b]):
    squared distance <= reach squared, as the KD-tree's ball query compares it."""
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
def _before(d, c, i, j):
    """Heap entry i leaves before entry j: nearer first, then the higher cell index."""
    return d[i] < d[j] or (d[i] == d[j] and c[i] > c[j])


@njit(cache=True)
def grid_dijkstra(free, nx, ny, cell, source, targets):
    """Distances to `source` over the free cells of an nx x ny 8-connected grid, and each
    cell's predecessor on its shortest path (-9999 where none), as scipy's dijkstra(directed=
    False) returns them for the grid's edge list; the search stops once every cell of
    `targets` is settled (the others keep what they have by then)."""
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
    offs = np.empty(8, np.int64)
    wts = np.empty(8)
    ok = np.empty(8, np.bool_)
    while size > 0:
        dv, v = hd[0], hc[0]
        size -= 1
        if size > 0:                      # sift the last entry down from the root
            hd[0], hc[0] = hd[size], hc[size]
            k = 0
            while True:
                a = 2 * k + 1
                if a >= size:
                    break
                b = a + 1
                if b < size and _before(hd, hc, b, a):
                    a = b
                if _before(hd, hc, a, k):
                    hd[a], hd[k] = hd[k], hd[a]
                    hc[a], hc[k] = hc[k], hc[a]
                    k = a
                else:
                    break
        if dist[v] < dv:                  # stale: v was settled at a shorter distance
            continue
        done[v] = True
        if is_target[v]:
            waiting -= 1
            if waiting == 0:
                break
        x, y = v % nx, v // nx
        offs[0], wts[0], ok[0] = 1, straight, x + 1 < nx
        offs[1], wts[1], ok[1] = nx - 1, diag, y + 1 < ny and x >= 1
        offs[2], wts[2], ok[2] = nx, straight, y + 1 < ny
        offs[3], wts[3], ok[3] = nx + 1, diag, y + 1 < ny and x + 1 < nx
        offs[4], wts[4], ok[4] = -nx - 1, diag, y >= 1 and x >= 1
        offs[5], wts[5], ok[5] = -nx, straight, y >= 1
        offs[6], wts[6], ok[6] = -nx + 1, diag, y >= 1 and x + 1 < nx
        offs[7], wts[7], ok[7] = -1, straight, x >= 1
        for e in range(8):
            if not ok[e]:
                continue
            u = v + offs[e]
            if not free[u]:
                continue
            nxt = dv + wts[e]
            if dist[u] > nxt:
                dist[u] = nxt
                pred[u] = v
                k = size                  # push, sift up
                size += 1
                hd[k], hc[k] = nxt, u
                while k > 0:
                    p = (k - 1) // 2
                    if _before(hd, hc, k, p):
                        hd[p], hd[k] = hd[k], hd[p]
                        hc[p], hc[k] = hc[k], hc[p]
                        k = p
                    else:
                        break
    dist[~done] = np.inf
    return dist, pred
