"""Compiled sorting helpers shared by the numba kernels of sim/ and policies/ (below both, so
either may call them): a stable counting sort into CSR groups, and insertion sorts (and the
bounded insertion of a k-nearest list) for the short rows the kernels order (a robot's
constraints or neighbours: a few dozen at most).

Why not numpy.argsort inside the kernels: numba's argsort is not stable for every kind and
would triple the first compile; these loops are linear (grouping) or quadratic in a row that
is short, and their tie order is fixed (stable), which the kernels' bit-for-bit contracts
rely on.

reference: numpy.argsort(kind="stable") (tests/test_sort_kernel.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def group(owner: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Stable counting sort of rows by owner (0 <= owner < n): start (n + 1) and the rows in
    that order, so the rows of owner r are rows[start[r]:start[r + 1]] in their input order."""
    start = np.zeros(n + 1, np.int64)
    for q in range(len(owner)):
        start[owner[q] + 1] += 1
    for r in range(n):
        start[r + 1] += start[r]
    fill = start[:n].copy()
    rows = np.empty(len(owner), np.int64)
    for q in range(len(owner)):
        rows[fill[owner[q]]] = q
        fill[owner[q]] += 1
    return start, rows


@njit(cache=True)
def sort_values(a: np.ndarray, lo: int, hi: int) -> None:
    """Sort a[lo:hi] ascending in place (insertion sort)."""
    for u in range(lo + 1, hi):
        v = a[u]
        w = u
        while w > lo and a[w - 1] > v:
            a[w] = a[w - 1]
            w -= 1
        a[w] = v


@njit(cache=True)
def sort_by_key(order: np.ndarray, count: int, key: np.ndarray, descending: bool) -> None:
    """Stable insertion sort of the indices order[:count] by key[index], ascending (or
    descending): equal keys keep their order, and a NaN key stays where it is."""
    for u in range(1, count):
        c = order[u]
        w = u - 1
        if descending:
            while w >= 0 and key[order[w]] < key[c]:
                order[w + 1] = order[w]
                w -= 1
        else:
            while w >= 0 and key[order[w]] > key[c]:
                order[w + 1] = order[w]
                w -= 1
        order[w + 1] = c


@njit(cache=True)
def insert_sorted(key: np.ndarray, item: np.ndarray, m: int, k: float, i: int) -> int:
    """Insert (k, i) into the m ascending pairs key[:m], item[:m] (insertion sort's step), the
    largest falling off once all len(key) places are taken; equal keys keep arrival order.
    Returns the new m. The caller skips a k no smaller than a full list's last key."""
    cap = len(key)
    u = m if m < cap else cap - 1
    while u > 0 and key[u - 1] > k:
        if u < cap:
            key[u], item[u] = key[u - 1], item[u - 1]
        u -= 1
    key[u], item[u] = k, i
    return m + 1 if m < cap else m
