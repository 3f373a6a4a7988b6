"""Compiled kernel of priority_orca's pair symmetrisation: each robot's nearest neighbours plus
the mirror of every pair of two active robots, so neither robot of a pair assumes a share of
the avoidance the other does not take. One pass over all robots, O(k) scratch a robot.

reference: numpy.unique of i * n + j over the pairs and their mirrors (tests/test_orca_waves.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..sim._sort_kernel import group, sort_values


@njit(cache=True)
def symmetric_pairs(idx: np.ndarray, n: int, done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """priority_orca._neighbours' pairs from the tree's (robots, k) nearest indices (n where
    none): each active robot's neighbours other than itself, plus the mirror of every pair of
    two active robots, without repeats, sorted by (i, j), as numpy.unique of i * n + j gives them."""
    nr, k = idx.shape
    owner = np.empty(2 * nr * k, np.int64)      # each pair and its mirror, in visiting order
    other = np.empty(2 * nr * k, np.int64)
    e = 0
    for a in range(nr):
        if done[a]:
            continue
        for c in range(k):
            j = idx[a, c]
            if j >= n or j == a:
                continue
            owner[e], other[e] = a, j
            e += 1
            if j < nr and not done[j]:
                owner[e], other[e] = j, a
                e += 1
    start, rows = group(owner[:e], nr)
    buf = other[:e][rows]
    out_i = np.empty(start[nr], np.int64)
    out_j = np.empty(start[nr], np.int64)
    m = 0
    for a in range(nr):
        lo, hi = start[a], start[a + 1]
        sort_values(buf, lo, hi)             # a row is about 2k long
        for u in range(lo, hi):
            if u == lo or buf[u] != buf[u - 1]:
                out_i[m] = a
                out_j[m] = buf[u]
                m += 1
    return out_i[:m].copy(), out_j[:m].copy()
