"""A predictor that raises mid-run, for the sweep's failing-run test (imported via `plugins:`)."""
from __future__ import annotations

from collision_course.predictors import PREDICTORS, Options


@PREDICTORS.register("explode_for_tests")
class Explode:
    Options = Options

    def __init__(self, options, table):
        self.options = options

    def predict(self, obs):
        if obs.step >= 2:
            raise RuntimeError("boom at step 2")
        from collision_course.predictors import Forecast
        return Forecast.empty(self.name)
