"""`pairs:` on every predictor: check only the listed pairs of bodies.

The thesis's MATLAB checks five fixed pairs (Figure 8), not every robot against every other
(Figure 9); watching one pair of a crowd is useful beyond the thesis too. Every predictor
takes the option (predictors/base.py declares it), and it is applied here, once, to whatever
the predictor returns: the predictor still observes every pair (its per-pair state stays what
it would be), but only the listed pairs' warnings reach the policy and the event log. Robot-wall
warnings are not pairs of bodies and pass unchanged.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Optional, Sequence

import numpy as np

from ..errors import UserError
from ..sim.keysets import member
from ..sim.types import Forecast


def problem(pairs: Optional[Sequence[Sequence[str]]], ids: Sequence[str],
            n_robots: int) -> Optional[tuple[tuple, str]]:
    """(path below the option, message) for the first bad entry of `pairs`, or None."""
    if pairs is None:
        return None
    index = {name: k for k, name in enumerate(ids)}
    for k, pair in enumerate(pairs):
        for m, name in enumerate(pair):
            if name not in index:
                from ..registry import did_you_mean
                shown = ", ".join(ids[:10]) + (", ..." if len(ids) > 10 else "")
                return (k, m), f"no body {name!r}{did_you_mean(name, ids)}; expected one of: {shown}"
        a, b = pair
        if a == b:
            return (k,), f"a pair needs two different bodies, got [{a}, {b}]"
        if index[a] >= n_robots and index[b] >= n_robots:
            return (k,), f"[{a}, {b}] are both obstacles; a checked pair needs a robot"
    return None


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
    def for_predictor(cls, options: Any, table) -> "PairFilter":
        return cls(getattr(options, "pairs", None), table.ids, table.n_robots)

    def __call__(self, fc: Forecast) -> Forecast:
        if not self.active:
            return fc
        keep = member(fc.i * self.n + fc.j, self.keys)
        if keep.all():
            return fc
        return dataclasses.replace(fc, i=fc.i[keep], j=fc.j[keep], ttc=fc.ttc[keep])

    def pair_list(self) -> tuple[np.ndarray, np.ndarray]:
        """The listed pairs as index arrays (i < j), sorted."""
        return self.keys // self.n, self.keys % self.n


def check_scenario_pairs(options: Any, scenario, src: str, node) -> None:
    """Loader hook: a bad `predictor.pairs` entry is reported at its own file:line."""
    from ..errors import ScenarioError
    from ..scenario.loader import format_path, line_of

    ids = [b.id for b in scenario.bodies()]
    found = problem(getattr(options, "pairs", None), ids, len(scenario.robots))
    if found is None:
        return
    where, message = found
    loc = ("predictor", "pairs", *where)
    raise ScenarioError(src, format_path(loc), message, line_of(node, loc))
