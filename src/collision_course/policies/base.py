"""The avoidance-policy interface: preferred commands in, adjusted commands and flags out."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..predictors.base import Forecast
from ..registry import Registry
from ..state import BodyTable, Observation

# Maneuver flags per robot; the simulation turns their changes into maneuver events.
SLOW, SPEED_UP, TURN = 1, 2, 4
ACTIONS = ((SLOW, "slow"), (SPEED_UP, "speed_up"), (TURN, "turn"))


class Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


@dataclass
class Command:
    """Heading (rad) and speed (m/s) for each robot."""

    heading: np.ndarray
    speed: np.ndarray

    @property
    def velocity(self) -> np.ndarray:
        return self.speed[:, None] * np.column_stack((np.cos(self.heading), np.sin(self.heading)))

    @classmethod
    def from_velocity(cls, v: np.ndarray, fallback_heading: np.ndarray) -> "Command":
        speed = np.hypot(v[:, 0], v[:, 1])
        heading = np.where(speed > 1e-12, np.arctan2(v[:, 1], v[:, 0]), fallback_heading)
        return cls(heading, speed)

    def copy(self) -> "Command":
        return Command(self.heading.copy(), self.speed.copy())


@dataclass
class Context:
    """What a policy may know besides the observation: who is done, what each robot wants."""

    table: BodyTable
    done: np.ndarray            # (n_robots,) bool: arrived robots are parked
    dt: float


class Policy(Protocol):
    name: ClassVar[str]
    Options: ClassVar[type[BaseModel]]

    def __init__(self, options: BaseModel, table: BodyTable, scenario) -> None: ...

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        """Return the commands to steer by and the maneuver flags (n_robots,) of this step."""


POLICIES: Registry = Registry("avoidance policy")
