"""Collision-course predictors, one module each, found by name in PREDICTORS."""
from .base import PREDICTORS, Forecast, Options, Predictor, VelocitySource, contact_time
from . import cone, cpa, los, none, rollout  # noqa: F401  (registration)

__all__ = ["PREDICTORS", "Forecast", "Options", "Predictor", "VelocitySource", "contact_time"]
