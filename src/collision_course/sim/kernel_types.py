"""Named tuples that compiled kernels of several packages take as arguments.

numba reads a named tuple's fields by name, so a kernel that needs every body's state takes
one `Bodies` instead of five positional arrays. The types live here, below the kernels of
sim/, predictors/ and policies/ that read them, and import no numba: callers build them
before the kernel is loaded.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Bodies(NamedTuple):
    """Every body's position, velocity and radius, one contiguous float64 array (n,) per
    coordinate: the kernels read single bodies, not rows."""

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    radius: np.ndarray

    @classmethod
    def of(cls, pos: np.ndarray, vel: np.ndarray, radius: np.ndarray) -> Bodies:
        """From (n, 2) positions and velocities and (n,) radii."""
        f = np.ascontiguousarray
        return cls(f(pos[:, 0], dtype=np.float64), f(pos[:, 1], dtype=np.float64), f(vel[:, 0], dtype=np.float64),
                   f(vel[:, 1], dtype=np.float64), f(radius, dtype=np.float64))


class Circles(NamedTuple):
    """Discs (n,): centres and radii (m)."""

    x: np.ndarray
    y: np.ndarray
    r: np.ndarray


class Capsules(NamedTuple):
    """Segments a-b (S, 2) swept by radius r (S,), m: how walls are shaped."""

    a: np.ndarray
    b: np.ndarray
    r: np.ndarray
