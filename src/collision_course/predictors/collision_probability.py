"""`collision_probability`: P(a pair comes within the sum of radii inside the horizon).

Given each body's tracked mean and covariance (`velocity: tracked`, the default here), the
relative state of a pair, r = p_j - p_i and v = v_j - v_i, is Gaussian with the sum of the two
covariances (independent tracks). The pair collides within the horizon H when
min over t in [0, H] of |r + v t| <= R. That set is a swept capsule in (r, v) space with no
closed-form Gaussian measure, so the probability is *sampled*: M fixed quasi-random standard
normal draws (Halton points in bases 2, 3, 5, 7 through the normal quantile, and their mirror
images -z, so the set is symmetric with mean exactly zero) are mapped
through each pair's covariance factor and tested with the exact constant-velocity contact time.

Why sampled, not analytic or bounded: the short-encounter formula of orbital conjunction
analysis (the miss distance at the closest approach taken as 1-D Gaussian) fails exactly where
robots live, at close range, low relative speed and a horizon that cuts the encounter short;
bounds (Chebyshev, Boole over time) are conservative by construction, and their slack, which
varies with the geometry, would shift every threshold.
Sampling is exact up to its error, sqrt(p (1 - p) / M) <= 0.022 at M = 512 (less with
quasi-random points), and because the same draws are used every step, p moves smoothly as the states do
and the result is deterministic.

Pairs are screened before sampling: if the mean trajectory's closest approach within the
horizon is farther than R + `cutoff` standard deviations of the relative position (taken at
its largest over the horizon), p is set to 0 (for cutoff 5 the 2-D Gaussian's tail beyond it
is exp(-12.5) = 4e-6). Diverging pairs with tight tracks therefore get exactly 0.

It warns when p reaches `p_on` and keeps warning until p falls below `p_off` (sim/hysteresis.py's
ThresholdLatch), so one conflict is one warning episode, not a flicker. The reported time to
contact is the median contact time of the colliding draws. Without tracks (`velocity:
measured` / `estimated`) each observation is taken as one measurement with the sensing noise.
`scores()` gives every screened pair's probability, for the operating curve of `measure`.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..sim.geometry import contact_time
from ..sim.hysteresis import ThresholdLatch
from ..sim.state import BodyTable, Observation
from ..sim.types import Forecast
from .base import Options, Predictor, VelocitySource

CHUNK = 1 << 16          # pair-samples per block: bounds memory on large scenarios


class CollisionProbabilityOptions(Options):
    velocity: Literal["measured", "estimated", "tracked"] = Field(
        "tracked", description="where the means and covariances come from (tracked: the filter)")
    p_on: float = Field(0.6, gt=0, le=1, description="warn when the probability reaches this")
    p_off: float = Field(0.15, ge=0, le=1, description="stop warning when it falls below this")
    samples: int = Field(512, ge=16, le=65536, description="quasi-random draws per pair (a power of 2 is best)")
    cutoff: float = Field(5.0, gt=0, le=20, description="pairs farther than this many standard "
                                                        "deviations beyond contact get p = 0")

    @model_validator(mode="after")
    def _off_below_on(self) -> CollisionProbabilityOptions:
        if not self.p_off < self.p_on:
            raise ValueError(f"p_off ({self.p_off}) must be below p_on ({self.p_on})")
        return self


def halton(m: int, bases: tuple[int, ...] = (2, 3, 5, 7), skip: int = 1) -> np.ndarray:
    """(m, len(bases)) Halton points in (0, 1): radical inverses of 1..m, vectorised by digit."""
    k = np.arange(skip, skip + m, dtype=np.int64)
    out = np.zeros((m, len(bases)))
    for d, b in enumerate(bases):
        n, f = k.copy(), 1.0 / b
        while n.any():
            out[:, d] += f * (n % b)
            n //= b
            f /= b
    return out


def normal_draws(m: int) -> np.ndarray:
    """(m, 4) standard normal quasi-random draws: Halton points through the normal quantile,
    with their mirror images (-z), so the set is symmetric and its mean is exactly zero."""
    from scipy.special import ndtri

    half = ndtri(halton((m + 1) // 2))
    return np.concatenate([half, -half])[:m]


def pair_probability(dp: np.ndarray, dv: np.ndarray, S: np.ndarray, R: np.ndarray, horizon: float,
                     z: np.ndarray, cutoff: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """(probability, median contact time of the colliding draws) per pair.

    dp, dv: (M, 2) mean relative position and velocity; S: (M, 3) per-axis relative covariance
    (var p, cov pv, var v), the same for x and y; R: (M,) radii sums; z: (K, 4) standard normal
    draws (x position, x velocity, y position, y velocity).
    """
    m = len(R)
    p = np.zeros(m)
    ttc = np.full(m, np.inf)
    if m == 0:
        return p, ttc
    a, b, c = S[:, 0], S[:, 1], S[:, 2]
    sigma = np.sqrt(np.maximum(np.maximum(a, a + 2 * b * horizon + c * horizon ** 2), 0.0))
    near = _mean_closest(dp, dv, horizon) <= R + cutoff * sigma
    idx = np.flatnonzero(near)
    if len(idx) == 0:
        return p, ttc
    k = len(z)
    step = max(1, CHUNK // k)
    for s in range(0, len(idx), step):
        sel = idx[s:s + step]
        p[sel], ttc[sel] = _sampled(dp[sel], dv[sel], S[sel], R[sel], horizon, z)
    return p, ttc


def _mean_closest(dp: np.ndarray, dv: np.ndarray, horizon: float) -> np.ndarray:
    """Distance of the mean relative trajectory's closest approach within [0, horizon]."""
    vv = dv[:, 0] ** 2 + dv[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(vv > 0, -(dp[:, 0] * dv[:, 0] + dp[:, 1] * dv[:, 1]) / vv, 0.0)
    t = np.clip(t, 0.0, horizon)
    return np.hypot(dp[:, 0] + dv[:, 0] * t, dp[:, 1] + dv[:, 1] * t)


def _sampled(dp: np.ndarray, dv: np.ndarray, S: np.ndarray, R: np.ndarray, horizon: float,
             z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.maximum(S[:, 0], 1e-18)
    l00 = np.sqrt(a)
    l10 = S[:, 1] / l00
    l11 = np.sqrt(np.maximum(S[:, 2] - l10 * l10, 0.0))
    zxp, zxv, zyp, zyv = z[:, 0], z[:, 1], z[:, 2], z[:, 3]
    rx = dp[:, :1] + l00[:, None] * zxp
    ry = dp[:, 1:] + l00[:, None] * zyp
    vx = dv[:, :1] + l10[:, None] * zxp + l11[:, None] * zxv
    vy = dv[:, 1:] + l10[:, None] * zyp + l11[:, None] * zyv
    t = contact_time(np.stack((rx, ry), axis=-1), np.stack((vx, vy), axis=-1), R[:, None])
    hit = t <= horizon
    p = hit.mean(axis=1)
    ttc = np.full(len(R), np.inf)
    any_hit = hit.any(axis=1)
    if any_hit.any():
        th = np.where(hit[any_hit], t[any_hit], np.nan)
        ttc[any_hit] = np.nanmedian(th, axis=1)
    return p, ttc


class CollisionProbabilityPredictor(Predictor, name="collision_probability"):
    Options = CollisionProbabilityOptions

    def __init__(self, options: CollisionProbabilityOptions, table: BodyTable) -> None:
        self.options = options
        self.table = table
        self.velocity = VelocitySource(options.velocity, options.tracking)
        self.latch = ThresholdLatch(options.p_on, options.p_off)
        self.z = normal_draws(options.samples)
        self._scores = (np.empty(0, np.int64), np.empty(0), np.empty(0))
        self._t: float | None = None
        self._dt = 0.0

    def _covariance(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """Per-body per-axis (var p, cov pv, var v) and which bodies are known."""
        n = self.table.n
        if obs.tracks is not None:
            cov = obs.tracks.cov
            ok = obs.tracks.valid
            S = np.column_stack((cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 1]))
            return np.where(ok[:, None], S, 0.0), ok
        sp = obs.position_noise or 0.0
        sv = obs.velocity_noise or 0.0
        if self.options.velocity == "estimated":      # a difference of two noisy positions
            sv = np.sqrt(2.0) * sp / self._dt if self._dt > 0 else np.inf
        return np.tile([sp * sp, 0.0, sv * sv], (n, 1)), np.ones(n, bool)

    def predict(self, obs: Observation) -> Forecast:
        self._dt = obs.t - self._t if self._t is not None and obs.t > self._t else 0.0
        self._t = obs.t
        obs = self.velocity(obs)
        H = self.options.horizon
        S, ok = self._covariance(obs)
        n = self.table.n
        if n < 2:
            return Forecast.empty(self.name)
        # a filter's covariance can come out a hair below zero from rounding: clipped at 0,
        # as pair_probability does, so no NaN (and no numpy warning) reaches the screen
        spread = np.sqrt(np.maximum(np.maximum(S[:, 0], S[:, 0] + 2 * H * S[:, 1] + H * H * S[:, 2]), 0.0))
        vmax = float(np.hypot(obs.vel[ok, 0], obs.vel[ok, 1]).max(initial=0.0))
        radius = (2.0 * vmax * H + 2.0 * float(self.table.radius.max())
                  + 2.0 * self.options.cutoff * float(spread[ok].max(initial=0.0)) + 1e-9)
        i, j = obs.pairs_within(radius)
        both = ok[i] & ok[j]
        i, j = i[both], j[both]
        R = self.table.radius[i] + self.table.radius[j]
        dp = obs.pos[j] - obs.pos[i]
        dv = obs.vel[j] - obs.vel[i]
        p, ttc = pair_probability(dp, dv, S[i] + S[j], R, H, self.z, self.options.cutoff)
        keys = i * n + j
        live = p > 0
        self._scores = (keys[live], p[live], ttc[live])
        warned = self.latch.update(keys[live], p[live])
        k = keys[live][warned]
        return Forecast(self.name, k // n, k % n, ttc[live][warned])

    def scores(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last step's pairs with p > 0: (keys i * n + j, probability, time to contact)."""
        return self._scores
