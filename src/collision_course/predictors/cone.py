"""`cone`: the collision-cone form of Belkhouche's characterisation of a collision course.

With r = p_j - p_i (the line of sight, length D) and v = v_j - v_i, the pair is on collision
course when the range rate is negative (r . v < 0) and the relative velocity lies within
E = asin(R / D) of the line of sight: the angle beta between -v and r is at most E. A constant
LOS with a closing range (beta = 0) is the special case. Overlapping pairs (D <= R) warn with
time to contact 0.

Because sin(beta) = |r x v| / (D |v|) = DCPA / D and beta < 90 deg when closing, beta <= E is
exactly DCPA <= R: with an unbounded horizon `cone` warns on the same pairs as `cpa` (the
tests hold it to that with hypothesis). With a finite horizon it warns when the range / range
rate estimate (D - R) / (-dD/dt) is within the horizon; that tau is what a robot that knows
only range and range rate would compute, and it can differ from cpa's exact contact time.
"""
from __future__ import annotations

import numpy as np

from .base import ConstantVelocityPredictor


def cone_test(dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(on collision course, tau) per pair, from the collision-cone angles.

    dp, dv: (M, 2) relative position and velocity of j with respect to i; R: (M,) radii sums.
    tau is (D - R) / (-dD/dt), 0 for overlapping pairs, inf where not on course.
    """
    D = np.hypot(dp[:, 0], dp[:, 1])
    overlap = D <= R
    along = (dp * dv).sum(axis=1)                        # D * dD/dt
    cross = np.abs(dp[:, 0] * dv[:, 1] - dp[:, 1] * dv[:, 0])
    beta = np.arctan2(cross, -along)                     # angle between -v and the LOS
    E = np.arcsin(np.clip(R / np.maximum(D, 1e-300), 0.0, 1.0))
    on_course = overlap | ((along < 0) & (beta <= E))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):   # grazing: tau -> inf
        tau = np.where(on_course & ~overlap, (D - R) * D / np.where(along < 0, -along, 1.0), np.inf)
    return on_course, np.where(overlap, 0.0, tau)


class ConePredictor(ConstantVelocityPredictor, name="cone"):
    """tau <= H implies D - R <= H |dD/dt| <= 2 vmax H: inside the shared candidate radius."""

    def judge(self, dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return cone_test(dp, dv, R)
