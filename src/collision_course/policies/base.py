"""The avoidance-policy interface: preferred commands in, adjusted commands and flags out."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..registry import Registry
from ..sim.state import BodyTable, Observation
from ..sim.types import Command, Context, Forecast

class Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Policy(Protocol):
    name: ClassVar[str]
    Options: ClassVar[type[BaseModel]]

    def __init__(self, options: BaseModel, table: BodyTable, scenario) -> None: ...

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        """Return the commands to steer by and the maneuver flags (n_robots,) of this step."""


POLICIES: Registry = Registry("avoidance policy")
