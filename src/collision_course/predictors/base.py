"""The predictor interface: observe pairs, say which are on collision course and how soon."""
from __future__ import annotations

from typing import Any, ClassVar, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..registry import PREDICTORS, Plugin
from ..sim.geometry import pair_difference
from ..sim.state import BodyTable, Observation
from ..sim.tracking import TrackingOptions, VelocitySource
from ..sim.types import BuildContext, Forecast


class Options(BaseModel):
    """Options every predictor accepts; unknown keys are errors, never swallowed."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    horizon: float = Field(3.0, gt=0, strict=False, description="look-ahead, s")
    velocity: Literal["measured", "estimated", "tracked"] = Field(
        "measured", description="measured: the sensed velocities; estimated: finite differences "
                                "of the observed positions only (all the thesis's robot has); "
                                "tracked: a constant-velocity Kalman filter's estimates (tracking.py)")
    pairs: Optional[list[tuple[str, str]]] = Field(
        None, description="check only these pairs of body ids, e.g. [[r1, r2], [r3, r4]] (the "
                          "thesis's fixed pairs, Figure 8); default: every pair (sim/pairs.py)")
    tracking: TrackingOptions = Field(default_factory=lambda: TrackingOptions.model_validate({}),
                                      description="the filter behind velocity: tracked")
    hold: float = Field(0.0, ge=0, le=3600, description="s a warning persists after its condition "
                                                         "last held (sim/hysteresis.py)")
    confirm: int = Field(1, ge=1, le=1000, description="consecutive steps a condition must hold "
                                                        "before a warning starts")


class Predictor(Plugin, registry=PREDICTORS):
    """Base of every predictor: `class Mine(Predictor, name="mine")` registers it as `mine`.

    `build` is how the simulation makes one: by default `cls(options, ctx.table)`; a predictor
    that needs more of the run (rollout needs the world to fork) overrides it, so it gets what
    it needs at construction instead of a handle on the simulation afterwards.
    """

    Options: ClassVar[type[BaseModel]] = Options
    options: Any

    def __init__(self, options: Any, table: BodyTable) -> None:
        self.options = options

    @classmethod
    def build(cls, options: Any, ctx: BuildContext) -> Predictor:
        return cls(options, ctx.table)

    def predict(self, obs: Observation) -> Forecast:
        raise NotImplementedError

    @classmethod
    def window_radius(cls, options: Any) -> float | None:
        """The combined radius R this predictor tests every pair against when it is not the
        pair's sum of radii (the thesis's MATLAB uses 0.2 m for all), else None. Plots draw
        the +/-E window with it, so they need not know any predictor's options."""
        return None


class ConstantVelocityPredictor(Predictor):
    """Shared frame of the predictors that judge pairs from positions and velocities alone.

    Velocities come from the `velocity` option; candidates from the broad phase within a
    radius no pair touching within the horizon can exceed. A subclass says only how it judges
    the candidates: `judge(dp, dv, R) -> (on_course mask, time to contact)`.
    """

    def __init__(self, options: Any, table: BodyTable) -> None:
        self.options = options
        self.table = table
        self.velocity = VelocitySource(options.velocity, options.tracking)

    def predict(self, obs: Observation) -> Forecast:
        obs = self.velocity(obs)
        i, j, ttc = self.warned_pairs(obs, obs.candidate_radius(self.options.horizon))
        if len(i) == 0:
            return Forecast.empty(self.name)
        return Forecast(self.name, i, j, ttc)

    def warned_pairs(self, obs: Observation, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(i, j, time to contact) of the pairs within r that may touch within the horizon,
        sorted by (i, j); a predictor with a compiled kernel does it in one pass (cpa)."""
        i, j = obs.pairs_within(r)
        if len(i) == 0:
            return i, j, np.empty(0)
        on_course, ttc = self.judge_pairs(obs, i, j)
        hit = on_course & (ttc <= self.options.horizon)
        return i[hit], j[hit], ttc[hit]

    def judge_pairs(self, obs: Observation, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """judge() on the candidate pairs (i, j); a predictor with a compiled kernel fuses the
        gathering of pair differences into it (cpa)."""
        R = self.table.radius[i] + self.table.radius[j]
        return self.judge(pair_difference(obs.pos, i, j), pair_difference(obs.vel, i, j), R)

    def judge(self, dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError
