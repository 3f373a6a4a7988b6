"""Compiled passes over the Verlet pair list of `state.NeighbourCache`.

Why: the cached list holds every pair within the built radius (at N = 1,000 in dense traffic,
45,000 at the predictor's reach and 100,000 at the priority policy's), and every step it is
filtered by exact distance two or three times (predictor, metrics' smallest gap, the
policy). As numpy that is four gathers, a product, a mask and two compressions per call over
the whole list; here it is one pass in registers. The arithmetic is the numpy filter's,
operation for operation (no fastmath), so the pairs kept are exactly the same, in the same
order (tests/test_neighbour_kernel.py).

reference: the numpy paths of sim/state.py (_sorted_robot_pairs, NeighbourCache.pairs_within),
which small runs take (tests/test_neighbour_kernel.py).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._sort_kernel import group


@njit(cache=True)
def filter_pairs(x: np.ndarray, y: np.ndarray, i: np.ndarray, j: np.ndarray, r2: float) -> tuple[np.ndarray, np.ndarray]:
    """(i[k], j[k]) for the pairs with dx^2 + dy^2 <= r2 (dx = x[j] - x[i]), in list order."""
    n = len(i)
    oi = np.empty(n, np.int64)
    oj = np.empty(n, np.int64)
    m = 0
    for k in range(n):
        a, b = i[k], j[k]
        dx, dy = x[b] - x[a], y[b] - y[a]
        if dx * dx + dy * dy <= r2:
            oi[m] = a
            oj[m] = b
            m += 1
    return oi[:m].copy(), oj[:m].copy()


@njit(cache=True)
def adjacency(pairs: np.ndarray, n_robots: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The pair rows (a, b) that involve a robot, both directions, as CSR: the neighbours of
    body k are nbr[start[k]:start[k + 1]] (in the rows' order)."""
    owner = np.empty(2 * len(pairs), np.int64)      # both directions of a row, in row order
    other = np.empty(2 * len(pairs), np.int64)
    e = 0
    for k in range(len(pairs)):
        a, b = pairs[k, 0], pairs[k, 1]
        if min(a, b) < n_robots:
            owner[e], other[e] = a, b
            owner[e + 1], other[e + 1] = b, a
            e += 2
    start, rows = group(owner[:e], n)
    return start, other[:e][rows]


@njit(cache=True)
def sorted_pairs(pairs: np.ndarray, n_robots: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows (a, b) of a KD-tree's pair query as (i < j, i a robot) sorted by (i, j): two
    stable counting sorts (by j, then by i), linear in the pairs, instead of a lexsort."""
    m = 0
    lo = np.empty(len(pairs), np.int64)
    hi = np.empty(len(pairs), np.int64)
    for k in range(len(pairs)):
        a, b = pairs[k, 0], pairs[k, 1]
        if b < a:
            a, b = b, a
        if a < n_robots:
            lo[m], hi[m] = a, b
            m += 1
    by_j = group(hi[:m], n)[1]                   # indices into lo/hi, ordered by j
    lo_j = lo[by_j]
    by_i = group(lo_j, n)[1]                     # stable: equal i keep their order by j
    return lo_j[by_i], hi[by_j][by_i]


@njit(cache=True)
def smallest_gap(x: np.ndarray, y: np.ndarray, radius: np.ndarray, i: np.ndarray, j: np.ndarray, r2: float) -> tuple[int, float]:
    """(pairs within sqrt(r2), smallest surface gap |p_i - p_j| - r_i - r_j among them): the
    filter and the reduction of metrics.min_gap in one pass, with no pair arrays."""
    found = 0
    best = np.inf
    for k in range(len(i)):
        a, b = i[k], j[k]
        dx, dy = x[b] - x[a], y[b] - y[a]
        if dx * dx + dy * dy <= r2:
            found += 1
            gap = (math.hypot(dx, dy) - radius[a]) - radius[b]
            if gap < best:
                best = gap
    return found, best
