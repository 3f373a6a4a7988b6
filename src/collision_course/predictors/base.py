"""The predictor interface: observe pairs, say which are on collision course and how soon."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..registry import Registry
from ..state import BodyTable, Observation


class Options(BaseModel):
    """Options every predictor accepts; unknown keys are errors, never swallowed."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    horizon: float = Field(3.0, gt=0, strict=False, description="look-ahead, s")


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
    a = (dv * dv).sum(axis=-1)
    b = 2.0 * (dp * dv).sum(axis=-1)
    c = (dp * dp).sum(axis=-1) - R * R
    disc = b * b - 4.0 * a * c
    t = np.full(np.shape(c), np.inf)
    closing = (b < 0) & (disc >= 0) & (a > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = (-b - np.sqrt(np.where(closing, disc, 0.0))) / np.where(closing, 2.0 * a, 1.0)
    t = np.where(closing, np.maximum(root, 0.0), t)
    return np.where(c <= 0, 0.0, t)
