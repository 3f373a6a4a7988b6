"""`none`: never warns. The passive baseline for measuring what prediction buys."""
from __future__ import annotations

from ..sim.types import Forecast
from .base import Options, Predictor


class NoPredictor(Predictor, name="none"):
    Options = Options

    def __init__(self, options, table):
        self.options = options

    def predict(self, obs) -> Forecast:
        return Forecast.empty(self.name)
