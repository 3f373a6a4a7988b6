"""`none`: drive the preferred commands unchanged. The passive twin of every avoidance run."""
from __future__ import annotations

import numpy as np

from .base import Options, Policy


class NoAvoidance(Policy, name="none"):
    Options = Options

    def __init__(self, options, table, scenario):
        self.options = options

    def adjust(self, obs, preferred, forecast, ctx):
        return preferred, np.zeros(len(preferred.speed), dtype=np.int8)
