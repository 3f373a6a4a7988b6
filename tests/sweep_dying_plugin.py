"""A predictor that ends its own process, standing for a worker killed mid-run (out of
memory, a crashing extension): imported by sweep workers through a spec's `plugins:`."""
from __future__ import annotations

import os

from collision_course.predictors import PREDICTORS, Forecast, Predictor

if "die_for_tests" not in PREDICTORS:
    class Dying(Predictor, name="die_for_tests"):
        def predict(self, obs):
            if obs.step == 2:
                os._exit(3)
            return Forecast.empty("die_for_tests")
