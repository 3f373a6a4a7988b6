"""`pairs:` on every predictor: check only the listed pairs of bodies.

The thesis's MATLAB checks five fixed pairs (Figure 8), not every robot against every other
(Figure 9); watching one pair of a crowd is useful beyond the thesis too. Every predictor
takes the option (predictors/base.py declares it), and this filter is applied once to whatever
the predictor returns (by the simulation, and by measure's watchers): the predictor still
observes every pair (its per-pair state stays what it would be), but only the listed pairs' warnings reach the policy and the event log. Robot-wall
warnings are not pairs of bodies and pass unchanged.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Optional

import numpy as np

from ..errors import UserError
from ..scenario.pairs import problem
from .keysets import member
from .types import Forecast


class PairFilter:
    """Keeps the warnings of the listed pairs only; with no list, passes the forecast through."""

    def __init__(self, pairs: Optional[Sequence[Sequence[str]]], ids: Sequence[str], n_robots: int):
        found = problem(pairs, ids, n_robots)
        if found is not None:
            where, message = found
            raise UserError("predictor.pairs" + "".join(f"[{w}]" for w in where) + f": {message}")
        self.active = pairs is not None
        index = {name: k for k, name in enumerate(ids)}
        n = len(ids)
        keys = [min(index[a], index[b]) * n + max(index[a], index[b]) for a, b in (pairs or ())]
        self.keys = np.unique(np.array(keys, np.int64))
        self.n = n

    @classmethod
    def for_predictor(cls, options: Any, table) -> PairFilter:
        return cls(getattr(options, "pairs", None), table.ids, table.n_robots)

    def __call__(self, fc: Forecast) -> Forecast:
        if not self.active:
            return fc
        keep = member(fc.i * self.n + fc.j, self.keys)
        if keep.all():
            return fc
        return dataclasses.replace(fc, i=fc.i[keep], j=fc.j[keep], ttc=fc.ttc[keep])
