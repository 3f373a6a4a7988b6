"""`los`: the thesis's line-of-sight test (Pancholi 2011, section 3.1), done for every pair.

For each pair it remembers the previous LOS angle lambda and distance D. The pair is on
collision course when the new angle lies within lambda_prev +/- E, E = asin(R / D_prev), and D
decreases; D <= R counts as overlapping (ttc 0). Time to contact is (D - R) / (-dD/dt).

Unlike the thesis's MATLAB, every pair in range is examined (not one fixed partner), angles are
compared modulo 2 pi, and E is taken from the earlier sample, the one the window is built on.

The test uses positions only (even its default range comes from speed bounds), so
`velocity: measured | estimated` is accepted, as every predictor takes it, and changes nothing;
`velocity: tracked` makes it test the Kalman filter's positions instead of the raw ones.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from pydantic import Field

from ..sim.state import BodyTable, Observation
from ..sim.types import Forecast
from ..sim.variant import ThesisVariant
from .base import Options, Predictor, VelocitySource
from .los_thesis import MATLAB_R, Fix, ThesisLOS


class LOSOptions(Options, ThesisVariant):
    range: Optional[float] = Field(None, gt=0, description="only pairs closer than this (m); "
                                   "default: the farthest a pair can be and touch within the horizon")
    fix: list[Fix] = Field([], description="variant thesis only: bugs to fix one at a time")


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angle difference into [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


class LOSPredictor(Predictor, name="los"):
    Options = LOSOptions

    def __init__(self, options: LOSOptions, table: BodyTable) -> None:
        self.options = options
        self.table = table
        self._keys = np.empty(0, np.int64)
        self._lam = np.empty(0)
        self._dist = np.empty(0)
        self._t: float | None = None
        self._thesis = ThesisLOS(options, table, self.name) if options.variant == "thesis" else None
        self.velocity = VelocitySource(options.velocity, options.tracking)

    @classmethod
    def window_radius(cls, options: LOSOptions) -> float | None:
        """The MATLAB's R = 0.2 m for the thesis variant, unless its radius bug is fixed."""
        return MATLAB_R if options.variant == "thesis" and "radius" not in options.fix else None

    def _range(self, obs: Observation) -> float:
        """Default: the farthest two bodies at their top speeds can be and still touch within
        the horizon. Speed bounds, not measured velocities: this predictor sees positions only."""
        if self.options.range:
            return self.options.range
        vmax = float(self.table.top_speed.max())
        return 2.0 * vmax * self.options.horizon + 2.0 * float(self.table.radius.max())

    def predict(self, obs: Observation) -> Forecast:
        obs = self.velocity(obs)
        if self._thesis is not None:
            return self._thesis.predict(obs)
        i, j = obs.pairs_within(self._range(obs))
        d = obs.pos[j] - obs.pos[i]
        lam = np.arctan2(d[:, 1], d[:, 0])
        dist = np.hypot(d[:, 0], d[:, 1])
        R = self.table.radius[i] + self.table.radius[j]
        keys = i * self.table.n + j
        warn, ttc = self._test(keys, lam, dist, R, obs.t)
        self._keys, self._lam, self._dist, self._t = keys, lam, dist, obs.t
        return Forecast(self.name, i[warn], j[warn], ttc[warn])

    def _test(self, keys: np.ndarray, lam: np.ndarray, dist: np.ndarray, R: np.ndarray,
              t: float) -> tuple[np.ndarray, np.ndarray]:
        overlap = dist <= R
        ttc = np.where(overlap, 0.0, np.inf)
        if self._t is None or len(self._keys) == 0 or t <= self._t:
            return overlap, ttc
        pos = np.searchsorted(self._keys, keys)
        pos = np.minimum(pos, len(self._keys) - 1)
        known = self._keys[pos] == keys
        lam0, d0 = self._lam[pos], self._dist[pos]
        E = np.arcsin(np.clip(R / np.maximum(d0, 1e-300), 0.0, 1.0))
        closing = known & (dist < d0)
        on_course = closing & (np.abs(wrap(lam - lam0)) <= E)
        rate = (d0 - dist) / (t - self._t)
        with np.errstate(divide="ignore", invalid="ignore"):
            est = np.where(on_course, (dist - R) / np.where(on_course, rate, 1.0), np.inf)
        ttc = np.where(overlap, 0.0, np.maximum(est, 0.0))
        warn = overlap | (on_course & (ttc <= self.options.horizon))
        return warn, ttc
