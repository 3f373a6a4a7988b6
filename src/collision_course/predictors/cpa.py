"""`cpa`: the exact constant-velocity answer (closest point of approach).

Warns when two circles moving at their current velocities would touch within the horizon.
Candidates come from the broad phase with a radius no touching pair can exceed. With
`velocity: estimated` the velocities are finite differences of observed positions.
"""
from __future__ import annotations

import numpy as np

from ..sim.geometry import contact_time
from ..sim.kernel_types import Bodies
from ..sim.state import Observation
from .base import ConstantVelocityPredictor


class CPAPredictor(ConstantVelocityPredictor, name="cpa"):
    def warned_pairs(self, obs: Observation, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The broad phase's filter, judge() and the horizon in one compiled pass over the
        candidate list (_cpa_kernel.cpa_within): the same pairs and times, in the same order."""
        from ._cpa_kernel import cpa_within  # numba: imported on first use only
        pairs, r2 = obs.pair_candidates(r)
        if len(pairs) == 0:
            return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
        return cpa_within(Bodies.of(obs.pos, obs.vel, self.table.radius),
                          np.ascontiguousarray(pairs, dtype=np.int64), self.table.n_robots, r2,
                          float(self.options.horizon))

    def judge(self, dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        keep = _may_touch(dp, dv, R)
        t = np.full(len(R), np.inf)
        t[keep] = contact_time(dp[keep], dv[keep], R[keep])
        return keep, t


def _may_touch(dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Pairs that are closing or touching; the rest have contact time inf, so skip them.

    About half the candidates are moving apart. The tolerances keep every pair that
    contact_time could, by rounding, judge otherwise; those are then computed exactly.
    """
    closing = dp[:, 0] * dv[:, 0] + dp[:, 1] * dv[:, 1] <= 1e-9
    near = dp[:, 0] * dp[:, 0] + dp[:, 1] * dp[:, 1] <= R * R + 1e-9
    return closing | near
