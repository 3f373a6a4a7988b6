"""`los` with `variant: thesis`: the appendix MATLAB's collision test as printed, bugs included.

Lambda.M and Collision.M (Pancholi 2011, appendix), read line by line:

- `R = .2;` one constant radius (one robot's), not the sum of the pair's radii;
- `e = asin(R/r); sigma_min = SIGMA - e; sigma_max = SIGMA + e;` with SIGMA = atan2(Y2-Y1, X2-X1),
  never wrapped: an angle that crosses +/-pi jumps by 2 pi and the intervals cannot overlap;
- Collision.M warns when the previous and the current [lambda - E, lambda + E] intervals
  overlap, so the window on the change of lambda is E_prev + E_now, about 2E, not E;
- there is no test that the distance decreases: a pair moving apart on a constant bearing
  (parallel robots at one speed) warns for ever;
- Top.M's first iteration sets `previous_sigma = current_sigma + 1`, a 1 rad offset that
  suppresses the first test (unless E > 0.5 rad, that is r < 0.42 m);
- Top.M moves the robots first and samples after: the MATLAB never looks at the starting
  positions, so neither does this variant (its first sample is the one after the first move).

No time to contact is computed anywhere in the MATLAB: warnings carry ttc = inf.

`fix:` turns single bugs off, so each one's effect can be measured alone (docs/thesis.md):
`window` (|lambda - lambda_prev| <= E_prev, the written window), `distance` (D must decrease), `wrap` (compare
modulo 2 pi), `first` (no offset: the first sample is only remembered), `radius` (the pair's sum
of radii), `start` (sample the starting positions too).
"""
from __future__ import annotations

from typing import Any, Literal

import numpy as np

from ..sim.state import BodyTable, Observation
from ..sim.types import Forecast

MATLAB_R = 0.2          # Lambda.M: R = .2; % radius of circle
FIRST_OFFSET = 1.0      # Top.M: previous_sigma_min1 = current_sigma_min1 + 1;

Fix = Literal["window", "distance", "wrap", "first", "radius", "start"]


class ThesisLOS:
    """Per-pair memory of the previous interval, like Top.M's previous_sigma_min/max.

    All robot pairs are judged (pairs: narrows them to the MATLAB's five, sim/pairs.py);
    with `range` set (or a sensing range), only pairs closer than it. The MATLAB has no range: its five pairs are
    tested at any distance, so the default is every pair, which is O(N^2) and meant for
    thesis-sized scenes.
    """

    def __init__(self, options: Any, table: BodyTable, name: str = "los") -> None:
        self.name = name
        self.options = options
        self.table = table
        self.fix = frozenset(options.fix)
        self._keys = np.empty(0, np.int64)
        self._lo = np.empty(0)
        self._hi = np.empty(0)
        self._lam = np.empty(0)
        self._dist = np.empty(0)

    def _pairs(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        if self.options.range or obs.sensing_range is not None:
            return obs.pairs_within(self.options.range or np.inf)     # capped by the sensing range
        nr, n = self.table.n_robots, self.table.n
        i, j = np.triu_indices(n, 1)
        keep = i < nr
        return i[keep].astype(np.int64), j[keep].astype(np.int64)

    def predict(self, obs: Observation) -> Forecast:
        if obs.step == 0 and "start" not in self.fix:
            return Forecast.empty(self.name)        # Top.M moves before it looks
        i, j = self._pairs(obs)
        d = obs.pos[j] - obs.pos[i]
        lam = np.arctan2(d[:, 1], d[:, 0])                      # SIGMA = atan2(Y2-Y1, X2-X1)
        dist = np.sqrt(np.abs(d[:, 0]) ** 2 + np.abs(d[:, 1]) ** 2)
        R = self.table.radius[i] + self.table.radius[j] if "radius" in self.fix else MATLAB_R
        E = np.arcsin(np.clip(R / np.maximum(dist, 1e-300), 0.0, 1.0))   # e = asin(R/r)
        lo, hi = lam - E, lam + E
        keys = i * self.table.n + j
        at = np.minimum(np.searchsorted(self._keys, keys), max(len(self._keys) - 1, 0))
        known = self._keys[at] == keys if len(self._keys) else np.zeros(len(keys), bool)

        def previous(mem: np.ndarray, first: np.ndarray) -> np.ndarray:
            # sigma_first_flag == 0: previous_sigma = current_sigma + 1 (rad)
            return np.where(known, mem[at], first + FIRST_OFFSET) if len(mem) else first + FIRST_OFFSET

        p_lo, p_hi, p_lam = previous(self._lo, lo), previous(self._hi, hi), previous(self._lam, lam)
        p_dist = np.where(known, self._dist[at], dist) if len(self._dist) else dist
        if "wrap" in self.fix:
            # move the previous interval by whole turns to within pi of lam (exactly 0 if it is)
            turns = 2.0 * np.pi * np.round((p_lam - lam) / (2.0 * np.pi))
            p_lo, p_hi, p_lam = p_lo - turns, p_hi - turns, p_lam - turns
        if "window" in self.fix:
            p_E = 0.5 * (p_hi - p_lo)
            warn = np.abs(lam - p_lam) <= p_E
        else:
            # Collision.M: the four endpoint tests are "the two closed intervals overlap"
            warn = (lo <= p_hi) & (p_lo <= hi)
        if "distance" in self.fix:
            warn &= dist < p_dist
        if "first" in self.fix:
            warn &= known           # the first sample is remembered, never tested
        self._keys, self._lo, self._hi, self._lam, self._dist = keys, lo, hi, lam, dist
        return Forecast(self.name, i[warn], j[warn], np.full(int(warn.sum()), np.inf))

