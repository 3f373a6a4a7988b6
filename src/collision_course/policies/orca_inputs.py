"""The structured inputs of priority_orca's compiled solve (orca_core.solve_waves).

Named tuples of arrays: numba takes them as arguments and reads their fields by name, so the
kernel's signature is a few inputs grouped by what they describe (pairs, wall half-planes,
robots, the horizons) instead of twenty positional arrays whose order a caller must know.
They live here, below orca_core and _orca_waves_kernel, which both use them, and import no
numba: priority_orca builds them before the kernel is loaded.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class OrcaPairs(NamedTuple):
    """Pairs (robot i, neighbour j) of one step and what each pair's half-plane needs (P rows)."""

    i: np.ndarray         # int64: the robot whose program the pair constrains
    j: np.ndarray         # int64: the neighbour, clipped to robot indices (read only where robot_j)
    robot_j: np.ndarray   # bool: the neighbour is a robot (else an obstacle)
    free: np.ndarray      # bool: the neighbour takes no share (an obstacle or a parked robot)
    higher: np.ndarray    # bool: j's new velocity is solved first and avoided as known
    alpha0: np.ndarray    # float64: robot i's share of the avoidance, before any retry
    rel_pos: np.ndarray   # float64 (P, 2): p_j - p_i
    R: np.ndarray         # float64: combined radius with margins
    vel_i: np.ndarray     # float64 (P, 2): robot i's velocity now
    vel_j: np.ndarray     # float64 (P, 2): the velocity assumed for j when it is not solved first


class HalfPlanes(NamedTuple):
    """Constraints n . v >= b of robot `owner` (|n| = 1), one row each, sorted by owner."""

    owner: np.ndarray     # int64
    n: np.ndarray         # float64 (W, 2)
    b: np.ndarray         # float64


class OrcaRobots(NamedTuple):
    """Per robot (nr rows): what it wants, what it may do, and what stopping means for it."""

    vpref: np.ndarray     # float64 (nr, 2): preferred velocity
    vmax: np.ndarray      # float64: speed limit (the disc of the program)
    done: np.ndarray      # bool: arrived, not solved
    tau_min: np.ndarray   # float64: the shortest horizon before the robot stops instead
    halt: np.ndarray      # float64 (nr, 2): the velocity a stopped robot really has

    @classmethod
    def of(cls, vpref: np.ndarray, vmax: np.ndarray, done: np.ndarray, tau_min: float | np.ndarray,
           halt: np.ndarray | None = None) -> OrcaRobots:
        """The arrays as the kernel takes them: contiguous, `tau_min` one per robot (a number is
        every robot's), `halt` zero where not given (a robot that stops stands still)."""
        f8, c = np.float64, np.ascontiguousarray
        vpref, vmax = c(vpref, dtype=f8).reshape(-1, 2), c(vmax, dtype=f8)
        return cls(vpref, vmax, c(done, dtype=np.bool_),
                   np.broadcast_to(np.asarray(tau_min, dtype=f8), vmax.shape).copy(),
                   np.zeros((len(vmax), 2)) if halt is None else c(halt, dtype=f8).reshape(-1, 2))


class Horizon(NamedTuple):
    """The solve's times (s): every robot starts at `tau`; overlapping pairs separate within `dt`."""

    tau: float
    dt: float
