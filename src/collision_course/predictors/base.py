"""The predictor interface: observe pairs, say which are on collision course and how soon."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar, Literal, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..registry import Registry
from ..sim.state import BodyTable, Observation
from ..sim.types import Forecast
from ..sim.geometry import pair_difference
from .tracking import Tracker, TrackingOptions


class Options(BaseModel):
    """Options every predictor accepts; unknown keys are errors, never swallowed."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    horizon: float = Field(3.0, gt=0, strict=False, description="look-ahead, s")
    velocity: Literal["measured", "estimated", "tracked"] = Field(
        "measured", description="measured: the sensed velocities; estimated: finite differences "
                                "of the observed positions only (all the thesis's robot has); "
                                "tracked: a constant-velocity Kalman filter's estimates (tracking.py)")
    tracking: TrackingOptions = Field(default_factory=TrackingOptions,
                                      description="the filter behind velocity: tracked")
    hold: float = Field(0.0, ge=0, le=3600, description="s a warning persists after its condition "
                                                         "last held (hysteresis.py)")
    confirm: int = Field(1, ge=1, le=1000, description="consecutive steps a condition must hold "
                                                        "before a warning starts")


class Predictor(Protocol):
    name: ClassVar[str]
    Options: ClassVar[type[BaseModel]]

    def __init__(self, options: BaseModel, table: BodyTable) -> None: ...

    def predict(self, obs: Observation) -> Forecast: ...


PREDICTORS: Registry = Registry("predictor")


def build_predictor(cls, options, table):
    """The one place a predictor is made: the options every predictor shares (hold, confirm)
    are applied around whatever it warns, the same way for all (hysteresis.py)."""
    from .hysteresis import with_hysteresis

    return with_hysteresis(cls(options, table), options, table.n)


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
            tracks = self.tracker.update(obs)
            return replace(obs, pos=tracks.pos, vel=tracks.vel, tracks=tracks, _tree=None)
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
        self.velocity = VelocitySource(options.velocity, options.tracking)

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
