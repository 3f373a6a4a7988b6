"""`none`: drive the preferred commands unchanged. The passive twin of every avoidance run."""
from __future__ import annotations

import numpy as np

from ..scenario.schema import Scenario
from ..sim.state import BodyTable, Observation
from ..sim.types import Command, Context, Forecast
from . import base
from .base import Options, Policy


class NoAvoidance(Policy, name="none"):
    Options = Options

    def __init__(self, options: base.Options, table: BodyTable, scenario: Scenario) -> None:
        self.options = options

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        return preferred, np.zeros(len(preferred.speed), dtype=np.int8)
