"""Numerical tolerances that several modules of the engine share, each named for what it means.

Tolerances whose meaning belongs to one module (a standing speed in kinematics.py, the
broad phase's reach slack in state.py, the circle fit's in _lidar_kernel.py) are named there;
these are the ones more than one module compares with. policies/tolerances.py takes
DIV_GUARD from here: a floor of a divisor means the same in the engine and its plug-ins.
"""
from __future__ import annotations

# floor of a squared length (or a length, a weight, a determinant) about to be divided by:
# keeps 0 / 0 out of the result without changing any quotient the geometry can produce
DIV_GUARD = 1e-300

# m (or m/s): a vector shorter than this has no direction (a closest point on the body's
# centre, a robot on its goal, a robot standing still); the caller falls back to another
NO_DIRECTION = 1e-12

# s: a time that reaches a limit (a hold, a coast) up to rounding counts as within it
TIME_SLACK = 1e-9

# a quotient of times (duration / dt, t x rate) within this below a whole number counts as
# that number, so that rounding does not add a step or a scan
WHOLE_SLACK = 1e-9
