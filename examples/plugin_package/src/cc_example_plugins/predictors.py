"""`tau`: the time to contact along the line of sight, range over range rate (TCAS's tau)."""
from __future__ import annotations

import numpy as np
from pydantic import Field

from collision_course.predictors import ConstantVelocityPredictor, Options


class TauOptions(Options):
    """The base options (horizon, velocity, pairs, hold, confirm) and the closing-speed floor."""

    min_closing: float = Field(0.05, ge=0, description="m/s: pairs closing slower than this never warn")


class RangeTau(ConstantVelocityPredictor, name="tau"):
    """Warn a pair whose surface gap, closed at its current range rate, vanishes within the horizon.

    ConstantVelocityPredictor gathers the candidate pairs (broad phase, velocity source) and
    asks only `judge`: vectorised over the pairs, no Python loop."""

    Options = TauOptions

    def judge(self, dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dist = np.hypot(dp[:, 0], dp[:, 1])
        gap = dist - R
        closing = -np.einsum("ij,ij->i", dp, dv) / np.maximum(dist, 1e-12)   # range rate, sign flipped
        ttc = np.where(gap <= 0, 0.0, gap / np.maximum(closing, 1e-12))
        return (closing > self.options.min_closing) | (gap <= 0), ttc
