"""Predictors: which pairs are on collision course, and how soon. One module per predictor.

A new predictor is one module here with `class Mine(Predictor, name="mine")` (see base.py) and
one line in pyproject.toml's `collision_course.predictors` entry points; a third-party package
declares the same entry point in its own metadata. The registry (`registry.PREDICTORS`) finds
them all by name on first lookup, so nothing below imports this package.

May import: `sim` (observations, Forecast, geometry, the world for look-ahead), `scenario`,
`errors`, `registry`. Never `policies`, `study`, `render`, `envs` or `cli`.
"""
from ..registry import PREDICTORS
from ..sim.geometry import contact_time
from ..sim.types import Forecast
from .base import ConstantVelocityPredictor, Options, Predictor, VelocitySource

__all__ = ["PREDICTORS", "ConstantVelocityPredictor", "Forecast", "Options", "Predictor",
           "VelocitySource", "contact_time"]
