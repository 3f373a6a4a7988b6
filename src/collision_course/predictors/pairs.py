"""`pairs:` on every predictor: the filter lives in sim/pairs.py (the simulation applies it to
whatever a predictor returns) and the rule in scenario/pairs.py (the loader checks it); this
name is kept for code that imported it from here."""
from ..scenario.pairs import problem
from ..sim.pairs import PairFilter

__all__ = ["PairFilter", "problem"]
