"""Where predictors and policies get their states: `velocity: measured | estimated | tracked`.

`VelocitySource` is the one object both use (it lives here, below both packages); `tracked`
is a constant-velocity Kalman filter per observed body, all bodies at once.

Why a filter: with 5 cm of position noise at 20 Hz, finite differences of positions have a
velocity error of sqrt(2) * 0.05 / 0.05 = 1.4 m/s, and even the sensed velocities carry 0.2
m/s; every constant-velocity predictor then flickers. A filter averages over time what one
sample cannot, and says how sure it is (the covariance `collision_probability` needs).

Model, per axis (x and y are the same filter run twice: isotropic noise, same measurements):
state [p, v], p' = p + v dt, v' = v + w with w the piecewise-constant white acceleration of
standard deviation `accel` (Q = accel^2 [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]). It measures the
sensed position (std position_noise) and, with `use_velocity`, the sensed velocity (std
velocity_noise). Because H is the identity (or [1, 0]) and the covariance is the same for x
and y, every update is a closed-form 2x2 over all bodies in one numpy pass: no per-body loop.

Noise: `noise: sensing` takes the standard deviations the observation carries (the scenario's
`sensing:` block); `noise: estimated`, or sensing that does not say, estimates them from the
data: the second difference of a constant-velocity position, p_k - 2 p_(k-1) + p_(k-2), has
variance 6 sigma_p^2, and the first difference of sensed velocities 2 sigma_v^2. Medians over
bodies and axes (divided by 0.455, the median of chi-square with one degree of freedom) are
robust to the few bodies that are accelerating or being pushed; a running mean over steps
then settles. Zero noise is floored at 1e-6 so the filter stays well posed.

Range: a body is measured at a step when some other robot is within the sensing range of it
(the robots share one picture). A track starts at first sight from that measurement (its
covariance the measurement's), coasts on prediction alone while unseen, and is dropped once
it has gone `coast` seconds without a measurement.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy.spatial import cKDTree

from .state import Observation, Tracks
from .tolerances import TIME_SLACK

FLOOR = 1e-6            # least noise std: keeps S = P + R invertible with perfect sensing
CHI2_1_MEDIAN = 0.4549364231195724


class TrackingOptions(BaseModel):
    """How `velocity: tracked` filters; every predictor accepts these under `tracking:`."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    noise: Literal["sensing", "estimated"] = Field(
        "sensing", description="sensing: the scenario's sensing noise; estimated: from the data")
    accel: float = Field(1.0, ge=0, le=100, description="std of the unmodelled acceleration, m/s^2")
    coast: float = Field(1.0, ge=0, le=3600, description="s a track survives without a measurement")
    use_velocity: bool = Field(True, description="fuse the sensed velocities as well as positions")


class NoiseEstimate:
    """Running, robust estimate of the sensing noise from the measurements themselves."""

    def __init__(self) -> None:
        self._p: list[np.ndarray] = []      # the last three position samples
        self._v: np.ndarray | None = None
        self._sp = self._sv = 0.0           # sums of per-step variance estimates
        self._np = self._nv = 0

    def update(self, pos: np.ndarray, vel: np.ndarray, seen: np.ndarray) -> None:
        """pos, vel: NaN where a body was not measured (then it takes part in no difference)."""
        self._p = (self._p + [np.where(seen[:, None], pos, np.nan)])[-3:]
        if len(self._p) == 3:
            d2 = self._p[2] - 2.0 * self._p[1] + self._p[0]
            d2 = d2[np.isfinite(d2)]
            if len(d2):
                self._sp += float(np.median(d2 * d2)) / CHI2_1_MEDIAN / 6.0
                self._np += 1
        v = np.where(seen[:, None], vel, np.nan)
        if self._v is not None:
            d1 = (v - self._v)[np.isfinite(v - self._v)]
            if len(d1):
                self._sv += float(np.median(d1 * d1)) / CHI2_1_MEDIAN / 2.0
                self._nv += 1
        self._v = v

    def stds(self, default: tuple[float, float]) -> tuple[float, float]:
        sp = np.sqrt(self._sp / self._np) if self._np else default[0]
        sv = np.sqrt(self._sv / self._nv) if self._nv else default[1]
        return float(sp), float(sv)


class Tracker:
    """Constant-velocity Kalman filters for every body of the table, run together.

    State: mean (N, 2, 2) as [axis][p, v] is kept as pos (N, 2) and vel (N, 2); covariance
    (N, 2, 2) per axis, shared by x and y. `update(obs)` returns the `Tracks` at obs.t. Calls
    at a time not after the last one return the last tracks (several predictors may share a
    tracker's observation in one step).
    """

    PRIOR = (0.1, 0.5)   # stds used before an estimated noise has data (first two steps)

    def __init__(self, options: TrackingOptions | None = None):
        self.options = options if options is not None else TrackingOptions.model_validate({})
        self.noise = NoiseEstimate()
        self._t: float | None = None
        self._n = -1
        self._tracks: Tracks | None = None

    def _reset(self, n: int) -> None:
        self._n = n
        self.pos = np.zeros((n, 2))
        self.vel = np.zeros((n, 2))
        self.P = np.zeros((n, 2, 2))
        self.valid = np.zeros(n, bool)
        self.unseen = np.full(n, np.inf)       # s since last measurement
        self._t = None

    def stds(self, obs: Observation) -> tuple[float, float]:
        """(position, velocity) noise std the filter uses now."""
        if self.options.noise == "sensing" and obs.position_noise is not None:
            sp, sv = obs.position_noise, obs.velocity_noise or 0.0
        else:
            sp, sv = self.noise.stds(self.PRIOR)
        return max(sp, FLOOR), max(sv, FLOOR)

    @staticmethod
    def seen(obs: Observation) -> np.ndarray:
        """Bodies some other robot senses now (all of them without a sensing range)."""
        n, nr = obs.table.n, obs.table.n_robots
        if obs.sensing_range is None:
            return np.ones(n, bool)
        if nr == 0:
            return np.zeros(n, bool)
        k = min(2, nr)
        d, idx = cKDTree(obs.pos[:nr]).query(obs.pos, k=k, distance_upper_bound=obs.sensing_range)
        d, idx = d.reshape(n, k), idx.reshape(n, k)
        other = (idx < nr) & (idx != np.arange(n)[:, None]) & np.isfinite(d)
        return other.any(axis=1)

    def update(self, obs: Observation) -> Tracks:
        n = obs.table.n
        if n != self._n or obs.pos.shape != (n, 2):
            self._reset(n)
        if self._t is not None and obs.t <= self._t and self._tracks is not None:
            return self._tracks
        seen = self.seen(obs)
        if self.options.noise == "estimated" or obs.position_noise is None:
            self.noise.update(obs.pos, obs.vel, seen)
        sp, sv = self.stds(obs)
        dt = 0.0 if self._t is None else obs.t - self._t
        self._predict(dt)
        self.unseen = np.where(self.valid, self.unseen + dt, np.inf)
        self._measure(obs, seen, sp, sv)
        self.valid &= self.unseen <= self.options.coast + TIME_SLACK
        self._t = obs.t
        self._tracks = self._publish(obs)
        return self._tracks

    def _predict(self, dt: float) -> None:
        if dt <= 0:
            return
        a2 = self.options.accel ** 2
        P = self.P
        p00 = P[:, 0, 0] + 2 * dt * P[:, 0, 1] + dt * dt * P[:, 1, 1] + a2 * dt ** 4 / 4
        p01 = P[:, 0, 1] + dt * P[:, 1, 1] + a2 * dt ** 3 / 2
        p11 = P[:, 1, 1] + a2 * dt * dt
        self.P = _sym(p00, p01, p11)
        self.pos = self.pos + dt * self.vel

    def _measure(self, obs: Observation, seen: np.ndarray, sp: float, sv: float) -> None:
        use_v = self.options.use_velocity
        new = seen & ~self.valid                      # first sight: start from the measurement
        if new.any():
            self.pos[new] = obs.pos[new]
            self.vel[new] = obs.vel[new] if use_v else 0.0
            # without a velocity measurement, a first sight knows only a speed bound
            v0 = sv * sv if use_v else float(max(obs.table.top_speed.max(initial=1.0), 1.0)) ** 2
            self.P[new] = np.array([[sp * sp, 0.0], [0.0, v0]])
        old = seen & self.valid
        if old.any():
            P = self.P[old]
            zp, zv = obs.pos[old] - self.pos[old], obs.vel[old] - self.vel[old]   # innovations
            if use_v:
                s00, s01, s11 = P[:, 0, 0] + sp * sp, P[:, 0, 1], P[:, 1, 1] + sv * sv
                det = s00 * s11 - s01 * s01
                i00, i01, i11 = s11 / det, -s01 / det, s00 / det          # S^-1
                # K = P S^-1 (2x2, symmetric P and S^-1)
                k00 = P[:, 0, 0] * i00 + P[:, 0, 1] * i01
                k01 = P[:, 0, 0] * i01 + P[:, 0, 1] * i11
                k10 = P[:, 1, 0] * i00 + P[:, 1, 1] * i01
                k11 = P[:, 1, 0] * i01 + P[:, 1, 1] * i11
                self.pos[old] += k00[:, None] * zp + k01[:, None] * zv
                self.vel[old] += k10[:, None] * zp + k11[:, None] * zv
                # Joseph-free form (I - K) P, symmetrised: K is optimal here
                q00 = (1 - k00) * P[:, 0, 0] - k01 * P[:, 1, 0]
                q01 = (1 - k00) * P[:, 0, 1] - k01 * P[:, 1, 1]
                q11 = -k10 * P[:, 0, 1] + (1 - k11) * P[:, 1, 1]
            else:
                s = P[:, 0, 0] + sp * sp
                k0, k1 = P[:, 0, 0] / s, P[:, 1, 0] / s
                self.pos[old] += k0[:, None] * zp
                self.vel[old] += k1[:, None] * zp
                q00 = (1 - k0) * P[:, 0, 0]
                q01 = (1 - k0) * P[:, 0, 1]
                q11 = P[:, 1, 1] - k1 * P[:, 0, 1]
            self.P[old] = _sym(q00, q01, q11)
        self.valid |= seen
        self.unseen[seen] = 0.0

    def _publish(self, obs: Observation) -> Tracks:
        v = self.valid
        pos = np.where(v[:, None], self.pos, obs.pos)
        vel = np.where(v[:, None], self.vel, 0.0)
        cov = np.where(v[:, None, None], self.P, np.inf)
        return Tracks(pos.copy(), vel.copy(), cov.copy(), v.copy(), np.where(v, self.unseen, np.inf))


def _sym(p00: np.ndarray, p01: np.ndarray, p11: np.ndarray) -> np.ndarray:
    out = np.empty((len(p00), 2, 2))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = p00, p01, p01, p11
    return out


class VelocitySource:
    """Gives a predictor the velocities its `velocity` option allows it to use.

    `measured` passes the observation through. `estimated` replaces every velocity with
    (p_now - p_prev) / (t_now - t_prev) of the *observed* positions, so sensing noise is
    differentiated too, as it would be on a real robot. With no earlier sample (the first
    step, or a repeated time) the estimate is zero: nothing is known to move yet.
    `tracked` replaces positions and velocities with a Kalman filter's means and attaches its
    `Tracks` (covariances, validity) to the observation (tracking.py).
    One instance per predictor instance: the previous sample is private state.
    """

    def __init__(self, mode: str, tracking: TrackingOptions | None = None):
        self.mode = mode
        self._pos: np.ndarray | None = None
        self._t: float | None = None
        self.tracker = Tracker(tracking) if mode == "tracked" else None

    def __call__(self, obs: Observation) -> Observation:
        if self.mode == "measured":
            return obs
        if self.tracker is not None:
            if obs.visible is not None and obs.tracks is not None:
                return obs          # lidar sensing: the picture is already the scans' tracks
            tracks = self.tracker.update(obs)
            return replace(obs, pos=tracks.pos, vel=tracks.vel, tracks=tracks, _tree=None)
        vel = np.zeros_like(obs.pos)
        if self._pos is not None and self._t is not None and self._pos.shape == obs.pos.shape and obs.t > self._t:
            vel = (obs.pos - self._pos) / (obs.t - self._t)
        self._pos, self._t = obs.pos.copy(), obs.t
        return replace(obs, vel=vel)
