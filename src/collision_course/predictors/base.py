"""The predictor interface: observe pairs, say which are on collision course and how soon."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar, Literal, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..registry import Registry
from ..state import BodyTable, Observation


class Options(BaseModel):
    """Options every predictor accepts; unknown keys are errors, never swallowed."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    horizon: float = Field(3.0, gt=0, strict=False, description="look-ahead, s")
    velocity: Literal["measured", "estimated"] = Field(
        "measured", description="measured: the sensed velocities; estimated: finite differences "
                                "of the observed positions only (all the thesis's robot has)")


from dataclasses import field as _field  # noqa: E402  (wall fields below)


@dataclass(frozen=True)
class Forecast:
    """Pairs (i < j) on collision course with their estimated time to contact (s)."""

    predictor: str
    i: np.ndarray
    j: np.ndarray
    ttc: np.ndarray
    # Robots on course for a static wall (optional, empty by default; see walls.py):
    # robot index, wall index (into the scenario's walls) and time to contact.
    wall_i: np.ndarray = _field(default_factory=lambda: np.empty(0, np.int64))
    wall: np.ndarray = _field(default_factory=lambda: np.empty(0, np.int64))
    wall_ttc: np.ndarray = _field(default_factory=lambda: np.empty(0, float))

    @classmethod
    def empty(cls, predictor: str) -> "Forecast":
        z = np.empty(0, np.int64)
        return cls(predictor, z, z, np.empty(0, float))

    def __len__(self) -> int:
        return len(self.i)

    def keys(self, n: int) -> np.ndarray:
        return self.i * n + self.j


class Predictor(Protocol):
    name: ClassVar[str]
    Options: ClassVar[type[BaseModel]]

    def __init__(self, options: BaseModel, table: BodyTable) -> None: ...

    def predict(self, obs: Observation) -> Forecast: ...


PREDICTORS: Registry = Registry("predictor")


def contact_time(dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Smallest t >= 0 with |dp + dv t| = R, 0 if already overlapping, inf if never.

    The closed form for constant-velocity circles; `cpa` warns on it and the tests hold the
    physics to it.
    """
    dpx, dpy, dvx, dvy = dp[..., 0], dp[..., 1], dv[..., 0], dv[..., 1]
    a = dvx * dvx + dvy * dvy            # columns, not .sum(axis=-1): 3x faster on (n, 2)
    b = 2.0 * (dpx * dvx + dpy * dvy)
    c = dpx * dpx + dpy * dpy - R * R
    disc = b * b - 4.0 * a * c
    closing = (b < 0) & (disc >= 0) & (a > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = (-b - np.sqrt(np.where(closing, disc, 0.0))) / np.where(closing, 2.0 * a, 1.0)
    t = np.where(closing, np.maximum(root, 0.0), np.inf)
    return np.where(c <= 0, 0.0, t)


def pair_difference(a: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """a[j] - a[i] for (N, 2) arrays, gathered column by column: fancy-indexing whole rows
    of an (N, 2) array is about ten times slower, and this runs over every candidate pair."""
    x, y = a[:, 0], a[:, 1]
    return np.column_stack((x[j] - x[i], y[j] - y[i]))


class VelocitySource:
    """Gives a predictor the velocities its `velocity` option allows it to use.

    `measured` passes the observation through. `estimated` replaces every velocity with
    (p_now - p_prev) / (t_now - t_prev) of the *observed* positions, so sensing noise is
    differentiated too, as it would be on a real robot. With no earlier sample (the first
    step, or a repeated time) the estimate is zero: nothing is known to move yet.
    One instance per predictor instance: the previous sample is private state.
    """

    def __init__(self, mode: str):
        self.mode = mode
        self._pos: np.ndarray | None = None
        self._t: float | None = None

    def __call__(self, obs: Observation) -> Observation:
        if self.mode == "measured":
            return obs
        vel = np.zeros_like(obs.pos)
        if self._pos is not None and self._pos.shape == obs.pos.shape and obs.t > self._t:
            vel = (obs.pos - self._pos) / (obs.t - self._t)
        self._pos, self._t = obs.pos.copy(), obs.t
        return replace(obs, vel=vel)


class ConstantVelocityPredictor:
    """Shared frame of the predictors that judge pairs from positions and velocities alone.

    Velocities come from the `velocity` option; candidates from the broad phase within a
    radius no pair touching within the horizon can exceed. A subclass says only how it judges
    the candidates: `judge(dp, dv, R) -> (on_course mask, time to contact)`.
    """

    Options = Options

    def __init__(self, options, table):
        self.options = options
        self.table = table
        self.velocity = VelocitySource(options.velocity)

    def predict(self, obs: Observation) -> Forecast:
        obs = self.velocity(obs)
        i, j = obs.pairs_within(obs.candidate_radius(self.options.horizon))
        if len(i) == 0:
            return Forecast.empty(self.name)
        R = self.table.radius[i] + self.table.radius[j]
        on_course, ttc = self.judge(pair_difference(obs.pos, i, j), pair_difference(obs.vel, i, j), R)
        hit = on_course & (ttc <= self.options.horizon)
        return Forecast(self.name, i[hit], j[hit], ttc[hit])

    def judge(self, dp: np.ndarray, dv: np.ndarray, R: np.ndarray):
        raise NotImplementedError
