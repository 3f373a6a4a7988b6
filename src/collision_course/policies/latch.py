"""Conflict latching: a warned pair stays in conflict for `hold` seconds after its last warning.

Predictors flicker near their thresholds (LOS at long range most of all); a policy acting on
the raw warnings would slow and restore on alternate steps. Latching is the hysteresis.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..sim.keysets import member, sorted_unique

# s: a key exactly `hold` past its last warning, up to the rounding of summed time steps, is kept
TIME_TOL = 1e-9


class Latch:
    def __init__(self, hold: float) -> None:
        self.hold = hold
        self.keys = np.empty(0, np.int64)
        self.seen = np.empty(0, float)

    def update(self, keys: np.ndarray, t: float, n: int, unsafe: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Add this step's warned keys (a * n + b); return the latched (a, b), sorted.

        A key past its hold is kept while `unsafe(a, b)` says releasing it would not be safe.
        """
        keys = sorted_unique(keys)
        if not len(self.keys):                 # nothing latched (walls, most steps): no merge
            self.keys, self.seen = keys, np.full(len(keys), t)
            return keys // n, keys % n
        old = ~member(self.keys, keys)
        expired = old & (t - self.seen > self.hold + TIME_TOL)
        if unsafe is not None and expired.any():
            k = self.keys[expired]
            expired[expired] = ~unsafe(k // n, k % n)
        old &= ~expired
        self.keys = np.concatenate((keys, self.keys[old]))
        self.seen = np.concatenate((np.full(len(keys), t), self.seen[old]))
        order = np.argsort(self.keys, kind="stable")
        self.keys, self.seen = self.keys[order], self.seen[order]
        return self.keys // n, self.keys % n
