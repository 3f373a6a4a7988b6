"""Hysteresis for warnings: one module, used the same way by every predictor.

Under sensing noise a raw test (cpa's contact time within the horizon, a probability above a
threshold) flips on and off from one step to the next, so one conflict becomes many short
warnings: an operator drowns in them and a warning that (re)started 0.2 s before impact is no
warning. Two standard cures, both per pair and vectorised over sorted pair keys:

- `confirm: N` (M-of-M confirmation): a warning starts only after the raw test has held on N
  consecutive steps, which removes single-step blips at the cost of (N - 1) steps of lead.
  A warning already on (held) is not re-confirmed: the raw test refreshes it at once.
- `hold: SECONDS` (a hold timer): once started, a warning persists until its raw test has not
  held for that long; its time to contact counts down from the last raw value meanwhile.
- `ThresholdLatch` (two thresholds, for scored tests such as `collision_probability`): a pair
  starts warning when its score reaches `on` and stops only when it falls below `off < on`.

`WarningHysteresis.for_predictor(options, table)` is what the simulation and `measure` apply
to every predictor's forecast; with the defaults (hold 0, confirm 1) it passes the forecast
through, so nothing changes. Wall warnings pass through unchanged: walls are not noisy.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .tolerances import TIME_SLACK
from .types import Forecast


class Hysteresis:
    """Confirm-then-hold filter over each step's warned pairs (keys i * n + j)."""

    def __init__(self, n: int, hold: float = 0.0, confirm: int = 1):
        self.n, self.hold, self.confirm = n, float(hold), int(confirm)
        self._keys = np.empty(0, np.int64)    # sorted: pairs with a streak or an active warning
        self._count = np.empty(0, np.int64)   # consecutive raw steps up to the last update (0: none)
        self._last = np.empty(0)              # time of the last confirmed raw step (-inf: never)
        self._ttc = np.empty(0)               # time to contact then
        self._on = np.empty(0, bool)          # warned at the last update

    def update(self, t: float, keys: np.ndarray, ttc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The raw warned pairs at t -> the pairs warned after hysteresis (sorted keys, ttc)."""
        keys = np.asarray(keys, np.int64)
        order = np.argsort(keys, kind="stable")
        keys, ttc = keys[order], np.asarray(ttc, float)[order]
        all_keys = np.union1d(self._keys, keys)
        count = np.zeros(len(all_keys), np.int64)
        last = np.full(len(all_keys), -np.inf)
        last_ttc = np.full(len(all_keys), np.inf)
        at_old = np.searchsorted(all_keys, self._keys)
        on = np.zeros(len(all_keys), bool)
        count[at_old], last[at_old], last_ttc[at_old], on[at_old] = self._count, self._last, self._ttc, self._on
        raw = np.zeros(len(all_keys), bool)
        at_new = np.searchsorted(all_keys, keys)
        raw[at_new] = True
        count = np.where(raw, count + 1, 0)
        confirmed = raw & ((count >= self.confirm) | on)
        ttc_all = np.full(len(all_keys), np.inf)
        ttc_all[at_new] = ttc
        last = np.where(confirmed, t, last)
        last_ttc = np.where(confirmed, ttc_all, last_ttc)
        held = ~confirmed & (t - last <= self.hold + TIME_SLACK)
        warned = confirmed | held
        with np.errstate(invalid="ignore"):           # never-confirmed pairs: inf - inf, unused
            out_ttc = np.where(confirmed, ttc_all, np.maximum(last_ttc - (t - last), 0.0))
        keep = raw | held
        self._keys, self._count, self._last = all_keys[keep], count[keep], last[keep]
        self._ttc, self._on = last_ttc[keep], warned[keep]
        return all_keys[warned], out_ttc[warned]

    def apply(self, t: float, fc: Forecast) -> Forecast:
        keys, ttc = self.update(t, fc.keys(self.n), fc.ttc)
        return dataclasses.replace(fc, i=keys // self.n, j=keys % self.n, ttc=ttc)


class ThresholdLatch:
    """Two-threshold latch on a per-pair score: on at >= `on`, off below `off` (off <= on)."""

    def __init__(self, on: float, off: float):
        if not off <= on:
            raise ValueError(f"off ({off}) must not exceed on ({on})")
        self.on, self.off = float(on), float(off)
        self._warned = np.empty(0, np.int64)     # sorted keys warned at the last update

    def update(self, keys: np.ndarray, score: np.ndarray) -> np.ndarray:
        """Mask over `keys` (unique) of the pairs warned now; pairs absent have score 0."""
        keys = np.asarray(keys, np.int64)
        was = np.isin(keys, self._warned, assume_unique=True)
        warned = (score >= self.on) | (was & (score >= self.off))
        self._warned = np.sort(keys[warned])
        return warned


class WarningHysteresis:
    """The run's collaborator for `hold` / `confirm`, applied after the pair filter, the way
    sim/pairs.py applies `pairs:`: the predictor itself is untouched, so its own
    per-pair state stays what it would be. Inactive (the defaults): passes forecasts through."""

    def __init__(self, n_bodies: int, hold: float = 0.0, confirm: int = 1):
        self.active = hold > 0 or confirm > 1
        self.filter = Hysteresis(n_bodies, hold, confirm)

    @classmethod
    def for_predictor(cls, options: Any, table) -> WarningHysteresis:
        return cls(table.n, getattr(options, "hold", 0.0), getattr(options, "confirm", 1))

    def __call__(self, t: float, fc: Forecast) -> Forecast:
        return self.filter.apply(t, fc) if self.active else fc
