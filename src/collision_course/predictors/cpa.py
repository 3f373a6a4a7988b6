"""`cpa`: the exact constant-velocity answer (closest point of approach).

Warns when two circles moving at their current velocities would touch within the horizon.
Candidates come from the broad phase with a radius no touching pair can exceed. With
`velocity: estimated` the velocities are finite differences of observed positions.
"""
from __future__ import annotations

import numpy as np

from .base import PREDICTORS, Forecast, Options, VelocitySource, contact_time


@PREDICTORS.register("cpa")
class CPAPredictor:
    Options = Options

    def __init__(self, options, table):
        self.options = options
        self.table = table
        self.velocity = VelocitySource(options.velocity)

    def predict(self, obs) -> Forecast:
        obs = self.velocity(obs)
        i, j = obs.pairs_within(obs.candidate_radius(self.options.horizon))
        if len(i) == 0:
            return Forecast.empty(self.name)
        R = self.table.radius[i] + self.table.radius[j]
        dp, dv = obs.pos[j] - obs.pos[i], obs.vel[j] - obs.vel[i]
        keep = _may_touch(dp, dv, R)
        i, j = i[keep], j[keep]
        t = contact_time(dp[keep], dv[keep], R[keep])
        hit = t <= self.options.horizon
        return Forecast(self.name, i[hit], j[hit], t[hit])


def _may_touch(dp, dv, R) -> np.ndarray:
    """Pairs that are closing or touching; the rest have contact time inf, so skip them.

    About half the candidates are moving apart. The tolerances keep every pair that
    contact_time could, by rounding, judge otherwise; those are then computed exactly.
    """
    closing = dp[:, 0] * dv[:, 0] + dp[:, 1] * dv[:, 1] <= 1e-9
    near = dp[:, 0] * dp[:, 0] + dp[:, 1] * dp[:, 1] <= R * R + 1e-9
    return closing | near
