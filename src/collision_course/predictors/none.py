"""`none`: never warns. The passive baseline for measuring what prediction buys."""
from __future__ import annotations

from pydantic import BaseModel

from ..sim.state import BodyTable, Observation
from ..sim.types import Forecast
from .base import Options, Predictor


class NoPredictor(Predictor, name="none"):
    Options = Options

    def __init__(self, options: BaseModel, table: BodyTable) -> None:
        self.options = options

    def predict(self, obs: Observation) -> Forecast:
        return Forecast.empty(self.name)
