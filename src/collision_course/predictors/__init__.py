"""Collision-course predictors, one module each, found by name in PREDICTORS."""
from .base import PREDICTORS, Forecast, Options, Predictor, contact_time
from . import cpa, los, none  # noqa: F401  (registration)

__all__ = ["PREDICTORS", "Forecast", "Options", "Predictor", "contact_time"]
