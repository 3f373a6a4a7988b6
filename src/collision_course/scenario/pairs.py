"""`predictor.pairs`: which bodies a listed pair may name (checked when a scenario loads).

The rule lives here, below the engine, because the loader checks it (with file:line) and the
simulation's filter (sim/pairs.py) refuses the same entries when built from code.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Optional

from ..registry import did_you_mean


def problem(pairs: Optional[Sequence[Sequence[str]]], ids: Sequence[str],
            n_robots: int) -> Optional[tuple[tuple, str]]:
    """(path below the option, message) for the first bad entry of `pairs`, or None."""
    if pairs is None:
        return None
    index = {name: k for k, name in enumerate(ids)}
    for k, pair in enumerate(pairs):
        for m, name in enumerate(pair):
            if name not in index:
                shown = ", ".join(ids[:10]) + (", ..." if len(ids) > 10 else "")
                return (k, m), f"no body {name!r}{did_you_mean(name, ids)}; expected one of: {shown}"
        a, b = pair
        if a == b:
            return (k,), f"a pair needs two different bodies, got [{a}, {b}]"
        if index[a] >= n_robots and index[b] >= n_robots:
            return (k,), f"[{a}, {b}] are both obstacles; a checked pair needs a robot"
    return None
