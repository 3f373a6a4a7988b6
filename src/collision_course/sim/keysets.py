"""Pair keys (i * n + j) kept as sorted int64 arrays: set operations by binary search.

Warning episodes and latched conflicts are diffed every step; np.isin sorts both sides each
time, while these arrays are kept sorted anyway.
"""
from __future__ import annotations

import numpy as np


def member(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.isin(a, b) for a sorted `b`."""
    if len(b) == 0:
        return np.zeros(len(a), dtype=bool)
    at = np.minimum(np.searchsorted(b, a), len(b) - 1)
    return b[at] == a


def sorted_unique(keys: np.ndarray) -> np.ndarray:
    """np.unique, skipped when the keys already are strictly increasing (the usual case)."""
    keys = np.asarray(keys, np.int64)
    if len(keys) < 2 or bool(np.all(keys[1:] > keys[:-1])):
        return keys
    return np.unique(keys)
