"""Compiled kernel of orca_core.best: per robot, the nearest feasible ORCA candidate.

Why a kernel: enumerating every candidate of every robot as arrays needs M*K^2 candidates
checked against K constraints each (M*K^3 memory: 8 GB at max_neighbors 64). Here each robot
is one loop with O(K) scratch. Why this exact walk and not RVO2's incremental LP: it returns
the very candidate the enumeration returned (same formulas, same EPS, same first-of-equals
order), so trajectories stay byte-identical; its bounds make it output-sensitive:
- a candidate is checked against the constraints only if it is nearer than the best so far
  (ties broken by its index in the enumeration order, as argmin did);
- lines are visited in order of their distance from the preferred velocity, and the pair
  loop stops once that distance exceeds the best: a crossing lies on both lines, so it is
  no nearer than the farther one;
- the constraint that rejected the last candidate is tried first (it usually rejects the next).

Candidate order (as before): 0 the clipped preferred velocity; 1+k the projection onto line
k; 1+K+k and 1+2K+k the two crossings of line k with the speed circle; 1+3K+p the crossing
of lines a < c, p their index in numpy.triu_indices(K, 1).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

EPS = 1e-7


@njit(cache=True)
def _feasible(x, y, vlim, n, b, lines, count, hint):
    """Whether (x, y) is in the disc and every real half-plane within EPS; -1 or the violator."""
    if math.hypot(x, y) > vlim:
        return False, hint[0]
    h = hint[0]
    if h >= 0 and b[h] - (n[h, 0] * x + n[h, 1] * y) > EPS:
        return False, h
    for q in range(count):
        k = lines[q]
        if b[k] - (n[k, 0] * x + n[k, 1] * y) > EPS:
            return False, k
    return True, h


@njit(cache=True)
def _better(cost, idx, best_cost, best_idx):
    return cost < best_cost or (cost == best_cost and idx < best_idx)


@njit(cache=True)
def _offer(x, y, idx, px, py, best_cost, best_idx, bx, by, vlim, n, b, lines, count, hint):
    """Candidate `idx` at (x, y) replaces the best if nearer (ties: lower idx) and feasible."""
    dx, dy = x - px, y - py
    cost = dx * dx + dy * dy
    if _better(cost, idx, best_cost, best_idx):
        good, hint[0] = _feasible(x, y, vlim, n, b, lines, count, hint)
        if good:
            return cost, idx, x, y
    return best_cost, best_idx, bx, by


@njit(cache=True)
def nearest_feasible(vpref, c0, vmax, N, B, mask):
    M, K = B.shape
    out = np.empty((M, 2))
    ok = np.zeros(M, np.bool_)
    lines = np.empty(K, np.int64)
    order = np.empty(K, np.int64)
    dist = np.empty(K)
    hint = np.full(1, -1, np.int64)
    for m in range(M):
        count = 0
        for k in range(K):
            if mask[m, k]:
                lines[count] = k
                count += 1
        out[m, 0], out[m, 1], ok[m] = nearest_one(vpref[m, 0], vpref[m, 1], c0[m, 0], c0[m, 1], vmax[m],
                                                  N[m], B[m], K, lines, count, order, dist, hint)
    return out, ok


@njit(cache=True)
def nearest_one(px, py, c0x, c0y, vm, n, b, K, lines, count, order, dist, hint):
    """One robot's program: lines[:count] index its real rows of n, b (K rows, K >= count;
    the candidate order, hence the first of equals, does not depend on K). order, dist and
    hint are scratch of K, K and 1 entries. Returns the velocity and whether it had room."""
    vlim = vm * (1 + 1e-9) + EPS
    hint[0] = -1
    best_cost, best_idx = np.inf, 0
    bx, by = c0x, c0y
    # 0: the preferred velocity clipped to the disc
    dx, dy = bx - px, by - py
    cost = dx * dx + dy * dy
    good, hint[0] = _feasible(bx, by, vlim, n, b, lines, count, hint)
    if good:
        best_cost = cost
    # one line: projection and the two circle crossings
    for q in range(count):
        k = lines[q]
        nx, ny, bk = n[k, 0], n[k, 1], b[k]
        s = bk - (nx * px + ny * py)
        dist[k] = s * s
        best_cost, best_idx, bx, by = _offer(px + s * nx, py + s * ny, 1 + k, px, py, best_cost, best_idx,
                                             bx, by, vlim, n, b, lines, count, hint)
        if abs(bk) <= vm:
            half = math.sqrt(max(vm * vm - bk * bk, 0.0))
            fx, fy = bk * nx, bk * ny
            tx, ty = -ny, nx
            for sign in range(2):
                if sign == 0:
                    x, y, idx = fx + half * tx, fy + half * ty, 1 + K + k
                else:
                    x, y, idx = fx - half * tx, fy - half * ty, 1 + 2 * K + k
                best_cost, best_idx, bx, by = _offer(x, y, idx, px, py, best_cost, best_idx, bx, by,
                                                     vlim, n, b, lines, count, hint)
    # line pairs, nearest lines first; a crossing is no nearer than its farther line
    for q in range(count):                 # insertion sort: K is small, and numba's
        order[q] = lines[q]                # argsort would triple the first compile
        u = q
        while u > 0 and dist[order[u - 1]] > dist[order[u]]:
            order[u - 1], order[u] = order[u], order[u - 1]
            u -= 1
    for u in range(1, count):
        far = order[u]
        if dist[far] > best_cost * (1 + 1e-9) + 1e-300:
            break
        for w in range(u):
            a, c = order[w], far
            if a > c:
                a, c = c, a
            nkx, nky, nlx, nly, bk, bl = n[a, 0], n[a, 1], n[c, 0], n[c, 1], b[a], b[c]
            det = nkx * nly - nky * nlx
            if not abs(det) > 1e-9:
                continue
            x = (bk * nly - bl * nky) / det
            y = (nkx * bl - nlx * bk) / det
            idx = 1 + 3 * K + a * K - a * (a + 1) // 2 + (c - a - 1)
            best_cost, best_idx, bx, by = _offer(x, y, idx, px, py, best_cost, best_idx, bx, by,
                                                 vlim, n, b, lines, count, hint)
    return bx, by, best_cost < np.inf
