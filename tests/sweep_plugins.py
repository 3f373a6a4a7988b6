"""Plug-ins that raise mid-run, standing for buggy third-party code.

Imported by the failure tests, and by sweep workers through a spec's `plugins:` list (so it
must stay an importable module, not a conftest fixture). Registration is idempotent: the
module may be imported by several test files in one process.
"""
from __future__ import annotations

import numpy as np

from collision_course.policies import POLICIES, Policy
from collision_course.predictors import PREDICTORS, Forecast, Predictor


def failing_predictor(name: str, at_step: int, error: Exception) -> None:
    """Register predictor `name`, which warns of nothing and raises `error` at `at_step`."""
    if name in PREDICTORS:
        return

    class Failing(Predictor, name=name):
        def predict(self, obs):
            if obs.step == at_step:
                raise error
            return Forecast.empty(name)


def failing_policy(name: str, at_step: int, error: Exception) -> None:
    """Register policy `name`, which drives the preferred commands and raises at `at_step`."""
    if name in POLICIES:
        return

    class FailingPolicy(Policy, name=name):
        def adjust(self, obs, preferred, forecast, ctx):
            if obs.step == at_step:
                raise error
            return preferred, np.zeros(len(preferred.speed), np.int8)


failing_predictor("explode_for_tests", 2, RuntimeError("boom at step 2"))
failing_predictor("explode_at_3", 3, ZeroDivisionError("simulated predictor bug"))
failing_predictor("explode_at_5", 5, ZeroDivisionError("simulated plug-in bug"))
failing_policy("explode_policy", 4, KeyError("simulated policy bug"))
