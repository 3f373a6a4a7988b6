"""Compiled kernel of the batched ORCA program: per robot, the nearest feasible ORCA candidate.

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
- the constraint that rejected the last candidate is tried first (it usually rejects the next);
- a preferred velocity inside the disc that every constraint admits ends the walk at once
  (cost 0 at index 0: nothing can be nearer, and ties go to the lower index).
Only the pair loop's order matters to its bound; the single-line candidates may be visited
in any order, since the answer is the minimum of (cost, index) over the feasible ones.

Candidate order (as before): 0 the clipped preferred velocity; 1+k the projection onto line
k; 1+K+k and 1+2K+k the two crossings of line k with the speed circle; 1+3K+p the crossing
of lines a < c, p their index in numpy.triu_indices(K, 1).

reference: tests/reference/orca.py:enumerate_best (and :best, the batched entry to this walk).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim._sort_kernel import sort_by_key
from .tolerances import DIV_GUARD, ROUNDING  # globals: numba freezes them into the kernel

EPS = 1e-7               # m/s a candidate may lie outside a half-plane and still count as inside it
PARALLEL = 1e-9          # |det| of two unit normals at or below which two lines have no crossing
_NO_INDEX = 1 << 62      # larger than any candidate's index: "none within the bound yet"


class Lines(NamedTuple):
    """One robot's half-planes n . v >= b: rows lines[:n_lines] of n (K, 2) and b (K,) are its
    real ones (K >= n_lines; the candidate order, hence the first of equals, does not depend on K)."""

    n: np.ndarray
    b: np.ndarray
    K: int
    lines: np.ndarray
    n_lines: int


@njit(cache=True)
def nearest_feasible(vpref: np.ndarray, c0: np.ndarray, vmax: np.ndarray, N: np.ndarray, B: np.ndarray,
                     mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per robot m, the program of its lines N[m], B[m] where mask[m]: the velocity and whether
    it had room (nearest_one, robot by robot)."""
    M, K = B.shape
    out = np.empty((M, 2))
    ok = np.zeros(M, np.bool_)
    lines = np.empty(K, np.int64)
    scratch = (np.empty(K, np.int64), np.empty(K))
    for m in range(M):
        count = 0
        for k in range(K):
            if mask[m, k]:
                lines[count] = k
                count += 1
        out[m, 0], out[m, 1], ok[m] = nearest_one((vpref[m, 0], vpref[m, 1]), (c0[m, 0], c0[m, 1]), vmax[m],
                                                  Lines(N[m], B[m], K, lines, count), scratch)
    return out, ok


@njit(cache=True)
def nearest_one(pref: tuple[float, float], c0: tuple[float, float], vm: float, lines: Lines,
                scratch: tuple[np.ndarray, np.ndarray]) -> tuple[float, float, bool]:
    """One robot's program: the point nearest the preferred velocity `pref` within speed vm
    that every line admits; c0 is pref clipped to the disc (candidate 0). scratch = (order,
    dist), K entries each. Returns the velocity and whether it had room."""
    return _walk(pref, c0, vm, lines, scratch, np.inf, -1)


@njit(cache=True)
def nearest_one_warm(pref: tuple[float, float], c0: tuple[float, float], vm: float, lines: Lines,
                     scratch: tuple[np.ndarray, np.ndarray], guess: tuple[float, float]) -> tuple[float, float, bool]:
    """nearest_one's answer, found faster when `guess` (the robot's velocity now, or its
    answer of an earlier pass) is admitted: then the answer is no farther from the
    preferred velocity than the guess, and every candidate farther than it is skipped
    unchecked. That is only a bound, never an answer: the walk then finds the same minimum
    of (cost, index) over the feasible candidates, if that lies within the bound; if nothing
    feasible lies within it (the guess was admitted only within EPS, or the answer is a
    candidate the walk skips as degenerate), the walk is made again without the bound. So
    the result is nearest_one's in every case, bit for bit (tests/test_orca_lp.py)."""
    wx, wy = guess
    px, py = pref
    n, b, _, rows, n_lines = lines
    good, h = _admits(wx, wy, vm * (1 + ROUNDING) + EPS, n, b, rows, n_lines, -1)
    if good:
        dx, dy = wx - px, wy - py
        vx, vy, found = _walk(pref, c0, vm, lines, scratch, dx * dx + dy * dy, h)
        if found:
            return vx, vy, True
    return _walk(pref, c0, vm, lines, scratch, np.inf, h)


@njit(cache=True)
def _walk(pref: tuple[float, float], c0: tuple[float, float], vm: float, program: Lines,
          scratch: tuple[np.ndarray, np.ndarray], bound: float, h: int) -> tuple[float, float, bool]:
    """The walk of nearest_one over the candidates no farther than `bound` (squared; inf:
    all), h the line to try first. Returns the velocity and whether a candidate was found.

    The feasibility test is one helper inlined at numba's IR level (`inline="always"`): a
    helper called as a function and taking the arrays costs a reference count per call. The
    program is unpacked here, once a walk, and the per-candidate helpers (_consider,
    _admits) take its arrays flat: unpacking a tuple of arrays in them costs reference
    counts per candidate (docs/performance.md)."""
    px, py = pref
    c0x, c0y = c0
    n, b, K, lines, count = program
    order, dist = scratch
    vlim = vm * (1 + ROUNDING) + EPS
    # unbounded: a candidate must be nearer than inf, index 0 first of equals (as argmin);
    # bounded: a candidate as far as the bound itself is taken too, whatever its index
    best_cost, best_idx = bound, (0 if bound == np.inf else _NO_INDEX)
    bx, by = c0x, c0y
    # candidates on at most one line: 0 the preferred velocity clipped to the disc, then per
    # line its projection and its two crossings with the speed circle
    for t in range(1 + 3 * count):
        if t == 0:
            x, y, idx = c0x, c0y, 0
        else:
            q, kind = (t - 1) // 3, (t - 1) % 3
            k = lines[q]
            nx, ny, bk = n[k, 0], n[k, 1], b[k]
            if kind == 0:
                s = bk - (nx * px + ny * py)
                dist[k] = s * s
                x, y, idx = px + s * nx, py + s * ny, 1 + k
            else:
                if not abs(bk) <= vm:
                    continue
                half = math.sqrt(max(vm * vm - bk * bk, 0.0))
                fx, fy = bk * nx, bk * ny
                tx, ty = -ny, nx
                if kind == 1:
                    x, y, idx = fx + half * tx, fy + half * ty, 1 + K + k
                else:
                    x, y, idx = fx - half * tx, fy - half * ty, 1 + 2 * K + k
        taken, best_cost, best_idx, bx, by, h = _consider(x, y, idx, px, py, best_cost, best_idx, bx, by,
                                                          vlim, n, b, lines, count, h)
        if taken and best_cost == 0.0 and best_idx == 0:   # nothing is nearer, and ties go to index 0
            return bx, by, True
    # line pairs, nearest lines first; a crossing is no nearer than its farther line
    for q in range(count):
        order[q] = lines[q]
    sort_by_key(order, count, dist, False)     # stable; K is small
    for u in range(1, count):
        far = order[u]
        if dist[far] > best_cost * (1 + ROUNDING) + DIV_GUARD:
            break
        for w in range(u):
            a, c = order[w], far
            if a > c:
                a, c = c, a
            nkx, nky, nlx, nly, bk, bl = n[a, 0], n[a, 1], n[c, 0], n[c, 1], b[a], b[c]
            det = nkx * nly - nky * nlx
            if not abs(det) > PARALLEL:
                continue
            x = (bk * nly - bl * nky) / det
            y = (nkx * bl - nlx * bk) / det
            idx = 1 + 3 * K + a * K - a * (a + 1) // 2 + (c - a - 1)
            _, best_cost, best_idx, bx, by, h = _consider(x, y, idx, px, py, best_cost, best_idx, bx, by,
                                                       vlim, n, b, lines, count, h)
    if best_idx == _NO_INDEX:
        return bx, by, False
    return bx, by, best_cost < np.inf


@njit(inline="always")
def _consider(x: float, y: float, idx: int, px: float, py: float, best_cost: float, best_idx: int, bx: float,
              by: float, vlim: float, n: np.ndarray, b: np.ndarray, lines: np.ndarray, count: int,
              h: int) -> tuple[bool, float, int, float, float, int]:
    """Candidate (x, y) of index idx against the best so far: nearer to (px, py), or as near
    with a lower index, and admitted by every line and the disc. Returns whether it was taken
    and the (possibly new) best cost, index, point, and the line to try first next time.
    Flat scalars and arrays, not tuples: this runs once per candidate, and unpacking a tuple
    of arrays here costs reference counts that the walk pays per candidate."""
    dx, dy = x - px, y - py
    cost = dx * dx + dy * dy
    if not (cost < best_cost or (cost == best_cost and idx < best_idx)):
        return False, best_cost, best_idx, bx, by, h
    good, h = _admits(x, y, vlim, n, b, lines, count, h)
    if good:
        return True, cost, idx, x, y, h
    return False, best_cost, best_idx, bx, by, h


@njit(inline="always")
def _admits(x: float, y: float, vlim: float, n: np.ndarray, b: np.ndarray, lines: np.ndarray, count: int,
            h: int) -> tuple[bool, int]:
    """Whether the speed disc (radius vlim) and every line admit (x, y), and the line to try
    first next time: h, the last one that rejected a candidate, is tried first here (it
    usually rejects the next one too) and is replaced by whichever line rejects this one."""
    if math.hypot(x, y) > vlim:
        return False, h
    if h >= 0 and b[h] - (n[h, 0] * x + n[h, 1] * y) > EPS:
        return False, h
    for u in range(count):
        k = lines[u]
        if b[k] - (n[k, 0] * x + n[k, 1] * y) > EPS:
            return False, k
    return True, h
