"""Collision-course predictors, one module each, found by name in PREDICTORS."""
from ..sim.geometry import contact_time
from ..sim.types import Forecast
from .base import PREDICTORS, Options, Predictor, VelocitySource, build_predictor
from . import collision_probability, cone, cpa, los, none, rollout  # noqa: F401  (registration)

__all__ = ["PREDICTORS", "Forecast", "Options", "Predictor", "VelocitySource", "build_predictor", "contact_time"]
