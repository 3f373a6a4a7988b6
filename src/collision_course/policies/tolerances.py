"""Numerical tolerances that several policies share, each named for what it means.

Tolerances whose meaning belongs to one module (a gap in metres in clearance.py, a time in
latch.py, an angle in priority.py, a speed in flags.py) are named there; these two are the
dimensionless ones that every geometric routine of the policies uses.
"""
from __future__ import annotations

# floor of a squared length (or a length) about to be divided by: the engine's
# (sim/tolerances.py), which the policies' geometry shares
from ..sim.tolerances import DIV_GUARD

__all__ = ["DIV_GUARD", "ROUNDING"]

# relative slack of a comparison with a bound computed in floating point (a speed cap, a
# squared radius): a value on the bound up to rounding counts as within it
ROUNDING = 1e-9
